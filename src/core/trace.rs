//! One combination over one wingbeat, every force term over time (`flapsweep trace`, SD02 Fig. 3).

use crate::core::kinematics::{self, Fourier};
use crate::core::model::{self, Consts};
use crate::core::params::{Params, Slot};
use crate::core::real::Vec3;
use crate::core::wing::Element;

/// Columns of a trace: (name, unit).
pub const TRACE_COLUMNS: &[(&str, &str)] = &[
    ("t", "s"),
    ("phase", "cycle"),
    ("phi", "deg"),
    ("theta", "deg"),
    ("psi", "deg"),
    ("alpha_r2", "deg"),
    ("speed_r2", "m/s"),
    ("trans_x", "N"),
    ("trans_y", "N"),
    ("trans_z", "N"),
    ("rot_x", "N"),
    ("rot_y", "N"),
    ("rot_z", "N"),
    ("added_x", "N"),
    ("added_y", "N"),
    ("added_z", "N"),
    ("force_x", "N"),
    ("force_y", "N"),
    ("force_z", "N"),
    ("torque_x", "N m"),
    ("torque_y", "N m"),
    ("torque_z", "N m"),
    ("power", "W"),
    ("force_xb", "N"),
    ("force_zb", "N"),
    ("force_vertical", "N"),
    ("force_horizontal", "N"),
];

/// The time series of one combination over one wingbeat of `time_samples` instants: one row per
/// sample, [`TRACE_COLUMNS`]; `r2_hat` is the wing's r̂2, where α and the speed are reported.
pub fn rows(
    p: &Params<f64>,
    fourier: &Fourier<f64>,
    elements: &[Element],
    r2_hat: f64,
    time_samples: usize,
) -> Vec<[f64; TRACE_COLUMNS.len()]> {
    let k = Consts::new(p);
    let period = kinematics::period(p);
    let r2 = r2_hat * p[Slot::WingLength];
    (0..time_samples)
        .map(|i| {
            let t = model::sample_time(period, i, time_samples);
            let (a, w) = model::instant(p, &k, fourier, elements, t);
            // Angle of attack and speed of the right wing at r̂2 (folded into [0°, 90°]).
            let pose = model::pose(&a);
            let s = model::section(&pose, k.hinge, k.body_velocity, k.body_rate);
            let (aa, bb) = (s.a0 + r2 * s.a1, s.b0 + r2 * s.b1);
            // A speed at the rounding level of its terms is zero there (docs/MODEL.md §5).
            let t2 = model::terms2(model::u0_terms2(&k), r2, s.a1, s.b1, s.omega_span);
            let moving = model::resolved(aa * aa + bb * bb, t2);
            let (aa, bb) = if moving { (aa, bb) } else { (0.0, 0.0) };
            let sum = |f: fn(&model::WingInstant<f64>) -> Vec3<f64>| f(&w[0]) + f(&w[1]);
            let fo = sum(|x| x.force);
            let body = model::turn_xz(fo.x, fo.z, p[Slot::BodyAngle]);
            let lab = model::turn_xz(fo.x, fo.z, p[Slot::StrokePlaneAngle]);
            let (tr, ro, ad, to) = (
                sum(|x| x.trans),
                sum(|x| x.rot),
                sum(|x| x.added),
                sum(|x| x.torque),
            );
            [
                t,
                t * p[Slot::Frequency],
                a.phi.to_degrees(),
                a.theta.to_degrees(),
                a.psi.to_degrees(),
                aa.abs().atan2(bb.abs()).to_degrees(),
                (aa * aa + bb * bb).sqrt(),
                tr.x,
                tr.y,
                tr.z,
                ro.x,
                ro.y,
                ro.z,
                ad.x,
                ad.y,
                ad.z,
                fo.x,
                fo.y,
                fo.z,
                to.x,
                to.y,
                to.z,
                w[0].power + w[1].power,
                // Body frame: x_b pitched up by χ0 from x_s (as in model::Summary).
                body.0,
                body.1,
                // Lab frame (as in model::Summary): up, and horizontal in the direction of flight.
                lab.1,
                lab.0,
            ]
        })
        .collect()
}
