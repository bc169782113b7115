//! The CPU fast path (`--backend cpu`): the model in f32 on all cores, laid out for the
//! compiler's vectoriser.
//!
//! It computes what `model::evaluate::<f32>` computes (the kernel's mirror) and is checked
//! against the f64 reference with the same bound as the GPU (`validate::run` on
//! [`FastPath`]), but it is organised for speed:
//!
//! * **Time samples in the lanes.** The kinematics, pose and section velocities of every time
//!   sample are computed [`LANES`] instants at a time (the reference's own generic functions
//!   in f32, through `kinematics::angles_lanes`; branch-free, with the polynomial tanh, asin,
//!   sin and cos of `real` and the CPU's floor, so the compiler vectorises them) into arrays over the time
//!   samples, and reused while consecutive combinations share them (in a grid the
//!   model axes vary fastest). The element loop then runs elements outside and time samples
//!   inside, [`LANES`] instants per instruction with no loop-carried dependence; the
//!   span-moment collapse, the force and torque assembly and the stroke sums run over the
//!   same arrays, [`LANES`] instants at a time with independent lane accumulators (float
//!   sums the compiler may vectorise without reassociating).
//! * **No branching on options in the hot loop.** The translational set, the rotational model
//!   and the rotation rate are const generic parameters: one specialised loop per combination
//!   of options, picked once per combination, and handed to the model's own force formulas
//!   (`model::local_forces` and its helpers, written branch-free for this: the U = 0 cases,
//!   the arctangent and SD02 Table 1 are selects) as constants, so their `match`es fold away.
//!   The fast path changes the loop order, not the formulas (but for `RECIPROCAL_U`: it
//!   multiplies by 1/U where the reference divides by U, one division instead of four).
//! * **Wide instructions where the CPU has them.** On x86-64 with AVX2 + FMA (checked at run
//!   time) the loops are compiled for those, and `real`'s polynomials take one fused
//!   multiply-add per Horner step (`real::horner`); elsewhere for the baseline (where an x86-64
//!   CPU without FMA computes each fused step in the C library, exactly but slowly).
//! * **The span-moment collapse** (`model::span_moment_sums`) where it is exact, as in the
//!   reference and the kernel.
//! * **All cores**, in rayon tasks of [`TASK_ROWS`] combinations that reuse their buffers.

use crate::backend::{Backend, BackendInfo, Device, Error, Job, Rows};
use crate::core::kinematics::{self, Angles, Fourier};
use crate::core::model::{
    self, Consts, Options, Pose, SpanMoments, Summary, CH10_CENTRE_OF_PRESSURE, ROT_CONSTANT,
    ROT_MEASURED, TRANS_WANG2004, TRANS_WHITNEY_WOOD2010,
};
use crate::core::params::{Choice, Params, RotationRate, Slot};
use crate::core::real::Vec3;
use crate::core::row::RowLayout;
use crate::core::wing::Element;
use crate::io::Dtype;
use crate::spec::Spec;
use rayon::prelude::*;

/// Time samples evaluated side by side (eight f32 lanes fill one AVX2 register).
pub const LANES: usize = 8;
/// Combinations per rayon task.
pub const TASK_ROWS: usize = 64;

/// The element table of a spec in structure-of-arrays form (f64 → f32).
#[derive(Clone, Debug)]
pub struct Layout {
    pub n: usize,
    pub r_hat: Vec<f32>,
    pub w_hat: Vec<f32>,
    pub c_hat: Vec<f32>,
    /// Per-element x̂0 (axis line), or `None` for the constant `model.axis`.
    pub x0_hat: Option<Vec<f32>>,
    /// The span moments of the collapse (`None` with an axis line).
    pub moments: Option<SpanMoments<f64>>,
}

impl Layout {
    pub fn new(elements: &[Element]) -> Layout {
        let column = |f: &dyn Fn(&Element) -> f64| elements.iter().map(|e| f(e) as f32).collect();
        let line = elements.iter().any(|e| !e.x0_hat.is_nan());
        Layout {
            n: elements.len(),
            r_hat: column(&|e| e.r_hat),
            w_hat: column(&|e| e.w_hat),
            c_hat: column(&|e| e.c_hat),
            x0_hat: line.then(|| column(&|e| if e.x0_hat.is_nan() { 0.0 } else { e.x0_hat })),
            moments: model::span_moments(elements),
        }
    }
}

/// One wing's per-instant data, structure of arrays over the time samples: its section
/// velocities (`model::Section`), tip speed and tip α̇ (`model::Tip`).
#[derive(Clone, Debug, Default)]
struct SectionTrack {
    a0: Vec<f32>,
    a1: Vec<f32>,
    b0: Vec<f32>,
    b1: Vec<f32>,
    da0: Vec<f32>,
    da1: Vec<f32>,
    db0: Vec<f32>,
    db1: Vec<f32>,
    omega_span: Vec<f32>,
    omega_span_dot: Vec<f32>,
    u_tip: Vec<f32>,
    rate_tip: Vec<f32>,
}

impl SectionTrack {
    /// The arrays in [`TIP`] order.
    fn arrays(&mut self) -> [&mut Vec<f32>; TIP] {
        [
            &mut self.a0,
            &mut self.a1,
            &mut self.b0,
            &mut self.b1,
            &mut self.da0,
            &mut self.da1,
            &mut self.db0,
            &mut self.db1,
            &mut self.omega_span,
            &mut self.omega_span_dot,
            &mut self.u_tip,
            &mut self.rate_tip,
        ]
    }
}

/// One wing's element sums (`model::Sums`) at every time sample, structure of arrays.
#[derive(Clone, Debug, Default)]
struct SumsTrack {
    trans_c: Vec<f32>,
    trans_n: Vec<f32>,
    rot_n: Vec<f32>,
    added_n: Vec<f32>,
    moment_c: Vec<f32>,
    moment_n: Vec<f32>,
    power: Vec<f32>,
}

impl SumsTrack {
    /// The arrays in field order.
    fn arrays(&mut self) -> [&mut Vec<f32>; 7] {
        [
            &mut self.trans_c,
            &mut self.trans_n,
            &mut self.rot_n,
            &mut self.added_n,
            &mut self.moment_c,
            &mut self.moment_n,
            &mut self.power,
        ]
    }

    /// `nt` zeros in every array.
    fn zero(&mut self, nt: usize) {
        for v in self.arrays() {
            v.clear();
            v.resize(nt, 0.0);
        }
    }
}

/// A [`Pose`] as 15 numbers: ê_s, ĉ, n̂, ω_w, ω̇_w (x, y, z of each).
const POSE: usize = 15;

/// The section velocities and `model::Tip`'s speed and α̇ as 12 numbers, in [`SectionTrack`]'s
/// field order.
const TIP: usize = 12;

/// `model::pose` of [`LANES`] instants: angles (φ, θ, ψ, their rates, their accelerations;
/// lanes = instants) to [`POSE`] components (a loop the vectoriser runs one lane per instant).
#[inline(always)]
fn pose_lanes(ang: &[[f32; LANES]; 9], out: &mut [[f32; LANES]; POSE]) {
    for l in 0..LANES {
        let a = Angles {
            phi: ang[0][l],
            theta: ang[1][l],
            psi: ang[2][l],
            dphi: ang[3][l],
            dtheta: ang[4][l],
            dpsi: ang[5][l],
            ddphi: ang[6][l],
            ddtheta: ang[7][l],
            ddpsi: ang[8][l],
        };
        let w = model::pose(&a);
        let v = [w.span, w.chord, w.normal, w.omega, w.omega_dot];
        for (i, c) in v.iter().enumerate() {
            out[3 * i][l] = c.x;
            out[3 * i + 1][l] = c.y;
            out[3 * i + 2][l] = c.z;
        }
    }
}

/// `model::wing_section` and `model::tip` of [`LANES`] instants from their [`POSE`]
/// components, as [`TIP`] components.
#[inline(always)]
fn tip_lanes(
    k: &Consts<f32>,
    pose: &[[f32; LANES]; POSE],
    mirror: bool,
    out: &mut [[f32; LANES]; TIP],
) {
    for l in 0..LANES {
        let v = |i: usize| Vec3::new(pose[3 * i][l], pose[3 * i + 1][l], pose[3 * i + 2][l]);
        let w = Pose {
            span: v(0),
            chord: v(1),
            normal: v(2),
            omega: v(3),
            omega_dot: v(4),
        };
        let s = model::wing_section(k, &w, mirror);
        let t = model::tip(k, &s);
        let c = [
            s.a0,
            s.a1,
            s.b0,
            s.b1,
            s.da0,
            s.da1,
            s.db0,
            s.db1,
            s.omega_span,
            s.omega_span_dot,
            t.u,
            t.rate,
        ];
        for (q, x) in c.iter().enumerate() {
            out[q][l] = *x;
        }
    }
}

/// Lanes `t0 .. t0 + LANES` of each array of `src` into `dst` (the arrays are padded to whole
/// blocks of lanes, [`padded`], so every copy has the constant size of a vector register).
#[inline(always)]
fn load_lanes<const K: usize, S: AsRef<[f32]>>(
    dst: &mut [[f32; LANES]; K],
    src: &[S; K],
    t0: usize,
) {
    for (d, s) in dst.iter_mut().zip(src) {
        d.copy_from_slice(&s.as_ref()[t0..t0 + LANES]);
    }
}

/// `src` into `dst[t0 .. t0 + LANES]` (like [`load_lanes`]).
#[inline(always)]
fn store_lanes(dst: &mut [f32], src: &[f32; LANES], t0: usize) {
    dst[t0..t0 + LANES].copy_from_slice(src);
}

/// `nt` time samples rounded up to whole blocks of [`LANES`]: the length of the per-instant
/// arrays (the instants past the end are computed, and left out of the stroke sums).
#[inline(always)]
fn padded(nt: usize) -> usize {
    nt.div_ceil(LANES) * LANES
}

/// `nt` entries in every array of `v`, for a loop that writes them all (no zeroing when the
/// length is already right).
#[inline(always)]
fn fit<'a>(v: impl IntoIterator<Item = &'a mut Vec<f32>>, nt: usize) {
    for v in v {
        if v.len() != nt {
            v.clear();
            v.resize(nt, 0.0);
        }
    }
}

/// Per-combination element factors and per-instant caches (buffers reused across a task's
/// combinations).
struct Ctx {
    n: usize,
    r: Vec<f32>,
    /// ½ρ c dr: q = qfac·U.
    qfac: Vec<f32>,
    /// ρ c² dr: rotational force = C_rot · rfac · α̇U · sgn B.
    rfac: Vec<f32>,
    /// c² dr: added mass = (¼πρ Ȧ − π/16 ρ c̄ α̈) · afac.
    afac: Vec<f32>,
    x0: Vec<f32>,
    /// The wing's pose ([`POSE`]) at every time sample, and the kinematic parameters it was
    /// made from: in a grid the model axes vary fastest, so consecutive combinations often
    /// share their kinematics, and the poses are then reused instead of recomputed.
    pose: [Vec<f32>; POSE],
    pose_key: Vec<f32>,
    /// The time samples of the caches (their arrays are [`padded`]).
    nt: usize,
    /// Both wings' section velocities at every time sample (right, left), made from `poses`
    /// and the slots in `section_key` (hinge, body velocity and rate, wing length, wings): like the
    /// poses, reused while consecutive combinations share them.
    sections: [SectionTrack; 2],
    section_key: [f32; 11],
    /// Both wings' element sums at every time sample (scratch).
    sums: [SumsTrack; 2],
    quarter_pi_rho: f32,
    sixteenth_pi_rho_cbar: f32,
    /// Σ c³ I(x̂0) dr and Σ r c³ I(x̂0) dr over the elements: the rotational drag's span
    /// integrals (docs/MODEL.md eq. 7.4), set by [`Ctx::fill`] where the drag is on.
    drag_span: [f32; 2],
}

impl Ctx {
    fn new(n: usize) -> Ctx {
        Ctx {
            n,
            r: vec![0.0; n],
            qfac: vec![0.0; n],
            rfac: vec![0.0; n],
            afac: vec![0.0; n],
            x0: vec![0.0; n],
            pose: Default::default(),
            pose_key: Vec::new(),
            nt: 0,
            sections: Default::default(),
            section_key: [f32::NAN; 11],
            sums: Default::default(),
            quarter_pi_rho: 0.0,
            sixteenth_pi_rho_cbar: 0.0,
            drag_span: [0.0; 2],
        }
    }

    /// Makes `poses` (and `axes`) those of `p` (recomputed only when a slot the kinematics
    /// read differs from the previous combination's). True when they were recomputed.
    #[inline(always)]
    fn poses_for(&mut self, p: &Params<f32>, fourier: &Fourier<f32>, time_samples: usize) -> bool {
        let family = p.choice(Slot::Family);
        let slots = kinematics::family_slots(family);
        let key_len = 3 + slots.len();
        let same = self.pose_key.len() == key_len
            && self.pose_key[0] == p[Slot::Family]
            && self.pose_key[1] == p[Slot::Frequency]
            && self.pose_key[2] == time_samples as f32
            && slots
                .iter()
                .zip(&self.pose_key[3..])
                .all(|(s, v)| p[*s] == *v);
        if same {
            return false;
        }
        self.pose_key.clear();
        self.pose_key
            .extend([p[Slot::Family], p[Slot::Frequency], time_samples as f32]);
        self.pose_key.extend(slots.iter().map(|s| p[*s]));
        let period = kinematics::period(p);
        self.nt = time_samples;
        fit(&mut self.pose, padded(time_samples));
        // Kinematics and poses [`LANES`] instants at a time.
        let mut t = [0f32; LANES];
        let mut ang = [[0f32; LANES]; 9];
        let mut pose = [[0f32; LANES]; POSE];
        for t0 in (0..time_samples).step_by(LANES) {
            for (l, tl) in t.iter_mut().enumerate() {
                *tl = model::sample_time(period, t0 + l, time_samples);
            }
            kinematics::angles_lanes(p, fourier, &t, &mut ang);
            pose_lanes(&ang, &mut pose);
            for (d, s) in self.pose.iter_mut().zip(&pose) {
                store_lanes(d, s, t0);
            }
        }
        true
    }

    /// Time samples in the caches.
    #[inline(always)]
    fn nt(&self) -> usize {
        self.nt
    }

    /// Makes `sections` those of `k` on `poses` (recomputed when the poses were, or when a
    /// slot they read differs from the previous combination's).
    #[inline(always)]
    fn sections_for(&mut self, k: &Consts<f32>, poses_changed: bool) {
        let (h, v, o) = (k.hinge, k.body_velocity, k.body_rate);
        let key = [
            h.x,
            h.y,
            h.z,
            v.x,
            v.y,
            v.z,
            o.x,
            o.y,
            o.z,
            k.length,
            k.wings as f32,
        ];
        let len = padded(self.nt());
        if !poses_changed && self.sections[0].a0.len() == len && key == self.section_key {
            return;
        }
        self.section_key = key;
        let mut pose = [[0f32; LANES]; POSE];
        let mut lanes = [[0f32; LANES]; TIP];
        for s in self.sections.iter_mut() {
            fit(s.arrays(), len);
        }
        for t0 in (0..len).step_by(LANES) {
            load_lanes(&mut pose, &self.pose, t0);
            // The left wing only where there is one (its sums are zeros otherwise).
            for (w, s) in self.sections.iter_mut().enumerate().take(k.wings.min(2)) {
                tip_lanes(k, &pose, w == 1, &mut lanes);
                for (d, l) in s.arrays().into_iter().zip(&lanes) {
                    store_lanes(d, l, t0);
                }
            }
        }
    }

    fn fill(&mut self, lay: &Layout, k: &Consts<f32>) {
        let (len, cbar, rho) = (k.length, k.mean_chord, k.rho);
        for i in 0..lay.n {
            let r = lay.r_hat[i] * len;
            let c = lay.c_hat[i] * cbar;
            let dr = lay.w_hat[i] * len;
            self.r[i] = r;
            self.qfac[i] = 0.5 * rho * c * dr;
            self.rfac[i] = rho * c * c * dr;
            self.afac[i] = c * c * dr;
            self.x0[i] = match &lay.x0_hat {
                Some(x) => x[i],
                None => k.axis,
            };
        }
        self.quarter_pi_rho = (std::f64::consts::FRAC_PI_4 as f32) * rho * k.added_mass;
        self.sixteenth_pi_rho_cbar =
            ((std::f64::consts::PI / 16.0) as f32) * rho * cbar * k.added_mass;
        if k.rot_drag != 0.0 {
            self.drag_span = [0.0; 2];
            for i in 0..lay.n {
                let c = lay.c_hat[i] * cbar;
                let f = c * c * c * model::rotational_drag_chord(self.x0[i]) * (lay.w_hat[i] * len);
                self.drag_span[0] += f;
                self.drag_span[1] += self.r[i] * f;
            }
        }
    }
}

/// The rotational drag (docs/MODEL.md eq. 7.4) of one wing at every time sample, added to its
/// sums where it is on: it depends on the element only through c³ I(x̂0) dr, so its element
/// sums are ½ C_rd ρ |ω_s| ω_s times the span integrals `span` = [Σ c³ I dr, Σ r c³ I dr] (exact:
/// the closed form of the reference's element loop), folded into the normal force, its span
/// moment and the power Σ f A = a0 Σ f + a1 Σ r f.
// Twin: the drag_n terms of model::blade_elements and model::span_moment_sums. Held by
// tests/fastpath.rs.
#[inline(always)]
fn drag_sums(k: &Consts<f32>, span: [f32; 2], s: &SectionTrack, out: &mut SumsTrack) {
    let nt = s.a0.len();
    let (a0, a1, os) = (&s.a0[..nt], &s.a1[..nt], &s.omega_span[..nt]);
    let (rn, mn, pw) = (
        &mut out.rot_n[..nt],
        &mut out.moment_n[..nt],
        &mut out.power[..nt],
    );
    for t in 0..nt {
        let g = model::rotational_drag(k, os[t]);
        let (f, m) = (g * span[0], g * span[1]);
        rn[t] += f;
        mn[t] += m;
        pw[t] += a0[t] * f + a1[t] * m;
    }
}

/// The option set of a specialised loop, as the model's functions take it (constant: their
/// `match`es fold away).
#[inline(always)]
fn options<const TR: usize, const RO: usize, const SP: bool>() -> Options {
    Options {
        translational: TR,
        rotational: RO,
        spanwise_rate: SP,
    }
}

/// `model::blade_elements` (without the |contribution| sums) at every time sample of one
/// wing: elements outside, time samples inside, so the inner loop has no loop-carried
/// dependence and the vectoriser runs it [`LANES`] instants at a time; each instant's sums
/// accumulate in `out` in the reference's element order.
// Twin: model::blade_elements — the same terms, the forces through `model::local_forces`; the
// element factors ½ρc dr, ρc² dr and c² dr are hoisted out of the time loop, so those products
// round in another order. Held to the f64 reference by tests/fastpath.rs (`validate::run`).
#[inline(always)]
fn element_sums<const TR: usize, const RO: usize, const SP: bool>(
    c: &Ctx,
    k: &Consts<f32>,
    s: &SectionTrack,
    out: &mut SumsTrack,
) {
    let nt = s.a0.len();
    out.zero(nt);
    let o = options::<TR, RO, SP>();
    let am_scale = c.quarter_pi_rho;
    let am_rate = c.sixteenth_pi_rho_cbar;
    let (a0, a1, b0, b1) = (&s.a0[..nt], &s.a1[..nt], &s.b0[..nt], &s.b1[..nt]);
    let (da0, da1, db0, db1) = (&s.da0[..nt], &s.da1[..nt], &s.db0[..nt], &s.db1[..nt]);
    let (os, osd, ut) = (&s.omega_span[..nt], &s.omega_span_dot[..nt], &s.u_tip[..nt]);
    let (tc, tn, rn) = (
        &mut out.trans_c[..nt],
        &mut out.trans_n[..nt],
        &mut out.rot_n[..nt],
    );
    let (an, mc, mn, pw) = (
        &mut out.added_n[..nt],
        &mut out.moment_c[..nt],
        &mut out.moment_n[..nt],
        &mut out.power[..nt],
    );
    let u0_terms2 = model::u0_terms2(k);
    for i in 0..c.n {
        let (ri, qf, rf, af, x0) = (c.r[i], c.qfac[i], c.rfac[i], c.afac[i], c.x0[i]);
        for t in 0..nt {
            let a = a0[t] + ri * a1[t];
            let b = b0[t] + ri * b1[t];
            let da = da0[t] + ri * da1[t];
            let db = db0[t] + ri * db1[t];
            let t2 = model::terms2(u0_terms2, ri, a1[t], b1[t], os[t]);
            let l = model::local_forces::<f32, true>(o, k, (a, b), t2, (da, db), x0, os[t], ut[t]);
            let q = qf * l.u;
            let trans_c = q * l.trans_c;
            let trans_n = q * l.trans_n;
            let rot_n = rf * l.rot;
            let added_n = (am_scale * da - am_rate * osd[t]) * af;
            let f_n = trans_n + rot_n + added_n;
            tc[t] += trans_c;
            tn[t] += trans_n;
            rn[t] += rot_n;
            an[t] += added_n;
            mc[t] += ri * trans_c;
            mn[t] += ri * f_n;
            pw[t] += f_n * a - trans_c * b;
        }
    }
}

/// `model::span_moment_sums` (without the |contribution| sums) at every time sample of one
/// wing, [`LANES`] instants at a time.
// Twin: model::span_moment_sums — the same terms, the forces through `model::local_forces`;
// the per-combination factors are hoisted out of the time loop. Held by tests/fastpath.rs.
#[inline(always)]
fn collapsed_sums<const TR: usize, const RO: usize, const SP: bool>(
    k: &Consts<f32>,
    m: &SpanMoments<f32>,
    s: &SectionTrack,
    out: &mut SumsTrack,
) {
    let nt = s.a0.len();
    fit(out.arrays(), nt);
    let o = options::<TR, RO, SP>();
    let (len, cbar) = (k.length, k.mean_chord);
    let half_rho = 0.5 * k.rho;
    let tq_scale = half_rho * cbar * len * len * len;
    let rn_scale = k.rho * cbar * cbar * len * len;
    let quarter_pi_rho = (std::f64::consts::FRAC_PI_4 as f32) * k.rho * k.added_mass;
    let sixteenth_pi_rho_cbar =
        ((std::f64::consts::PI / 16.0) as f32) * k.rho * cbar * k.added_mass;
    let am1_scale = quarter_pi_rho * cbar * cbar * len * len;
    let am0_scale = sixteenth_pi_rho_cbar * cbar * cbar * len;
    let (a1, b1, da1, db1) = (&s.a1[..nt], &s.b1[..nt], &s.da1[..nt], &s.db1[..nt]);
    let (os, osd, ut) = (&s.omega_span[..nt], &s.omega_span_dot[..nt], &s.u_tip[..nt]);
    let (tc_o, tn_o, rn_o) = (
        &mut out.trans_c[..nt],
        &mut out.trans_n[..nt],
        &mut out.rot_n[..nt],
    );
    let (an_o, mc_o, mn_o, pw_o) = (
        &mut out.added_n[..nt],
        &mut out.moment_c[..nt],
        &mut out.moment_n[..nt],
        &mut out.power[..nt],
    );
    for t in 0..nt {
        let l = model::local_forces::<f32, true>(
            o,
            k,
            (a1[t], b1[t]),
            model::terms2(0.0, 1.0, a1[t], b1[t], os[t]),
            (da1[t], db1[t]),
            k.axis,
            os[t],
            ut[t],
        );
        let tq = tq_scale * l.u;
        let tc = tq * l.trans_c;
        let tn = tq * l.trans_n;
        let rn = rn_scale * l.rot;
        let am1 = am1_scale * da1[t];
        let am0 = am0_scale * osd[t];
        tc_o[t] = tc * m.c_r2;
        tn_o[t] = tn * m.c_r2;
        rn_o[t] = rn * m.c2_r;
        an_o[t] = am1 * m.c2_r - am0 * m.c2;
        let fn_moment = tn * m.c_r3 + rn * m.c2_r2 + am1 * m.c2_r2 - am0 * m.c2_r;
        mc_o[t] = len * tc * m.c_r3;
        mn_o[t] = len * fn_moment;
        pw_o[t] = len * (a1[t] * fn_moment - b1[t] * tc * m.c_r3);
    }
}

/// A sum of `v` in [`LANES`] independent partial sums.
#[inline(always)]
fn lane_sum(v: &[f32]) -> f32 {
    let mut acc = [0f32; LANES];
    let mut chunks = v.chunks_exact(LANES);
    for ch in &mut chunks {
        for l in 0..LANES {
            acc[l] += ch[l];
        }
    }
    acc.iter().sum::<f32>() + chunks.remainder().iter().sum::<f32>()
}

/// One wing's force and torque at one instant from its sums (force components F_c, F_n and
/// their span moments M_c, M_n) and axes (ê_s, ĉ, n̂): the torque about the centre of mass,
/// at CH10's centre of pressure (`cop`) or integrated (`model::wing_instant`).
// Twin: model::wing_instant's force and torque — the normal force summed before it is
// multiplied by n̂. Held by tests/fastpath.rs.
#[inline(always)]
fn wing_force(
    (f_c, f_n, m_c, m_n): (f32, f32, f32, f32),
    (span, chord, normal): (Vec3<f32>, Vec3<f32>, Vec3<f32>),
    h: Vec3<f32>,
    cop: bool,
    lever: f32,
) -> (Vec3<f32>, Vec3<f32>) {
    let force = chord * f_c + normal * f_n;
    let at_cop = (h + span * lever).cross(force);
    let integrated = h.cross(force) + normal * m_c - chord * m_n;
    (force, if cop { at_cop } else { integrated })
}

/// A wing's sums at every instant as slices of one length, in [`SumsTrack`]'s field order.
#[inline(always)]
fn sums_slices(s: &SumsTrack, nt: usize) -> [&[f32]; 7] {
    [
        &s.trans_c[..nt],
        &s.trans_n[..nt],
        &s.rot_n[..nt],
        &s.added_n[..nt],
        &s.moment_c[..nt],
        &s.moment_n[..nt],
        &s.power[..nt],
    ]
}

/// The largest |v| (0 for none), in [`LANES`] independent partial maxima.
#[inline(always)]
fn lane_max_abs(v: &[f32]) -> f32 {
    let mut acc = [0f32; LANES];
    let mut chunks = v.chunks_exact(LANES);
    for ch in &mut chunks {
        for l in 0..LANES {
            acc[l] = acc[l].max(ch[l].abs());
        }
    }
    let m = acc.iter().fold(0f32, |m, x| m.max(*x));
    chunks.remainder().iter().fold(m, |m, x| m.max(x.abs()))
}

/// Stroke sums of both wings' force and torque (about the centre of mass), power, and the
/// peak |force| over the instants.
struct Stroke {
    force: Vec3<f32>,
    torque: Vec3<f32>,
    power: f32,
    peak: f32,
}

/// Both wings' force and torque from their sums at every instant (`model::wing_instant`, the
/// left wing mirrored; `TWO`: there is one), summed over the stroke [`LANES`] instants at a
/// time in independent lane accumulators, as are the power and the peak |force|.
#[inline(always)]
fn assemble<const TWO: bool>(ctx: &Ctx, k: &Consts<f32>) -> Stroke {
    let nt = ctx.nt();
    let len = padded(nt);
    let (h, cop) = (k.hinge, k.centre_of_pressure);
    let lever = CH10_CENTRE_OF_PRESSURE as f32 * k.length;
    let axes_src: [&[f32]; 9] = std::array::from_fn(|i| &ctx.pose[i][..len]);
    let right_src = sums_slices(&ctx.sums[0], len);
    let left_src = sums_slices(&ctx.sums[1], if TWO { len } else { 0 });
    let mut axes = [[0f32; LANES]; 9];
    let (mut right, mut left) = ([[0f32; LANES]; 7], [[0f32; LANES]; 7]);
    // Σ F (x, y, z), Σ τ (x, y, z), Σ P, and the peak |F|, per lane.
    let mut acc = [[0f32; LANES]; 8];
    for t0 in (0..nt).step_by(LANES) {
        let n = LANES.min(nt - t0);
        load_lanes(&mut axes, &axes_src, t0);
        load_lanes(&mut right, &right_src, t0);
        if TWO {
            load_lanes(&mut left, &left_src, t0);
        }
        for l in 0..LANES {
            let v = |i: usize| Vec3::new(axes[i][l], axes[i + 1][l], axes[i + 2][l]);
            let ax = (v(0), v(3), v(6));
            let part =
                |s: &[[f32; LANES]; 7]| (s[0][l], s[1][l] + s[2][l] + s[3][l], s[4][l], s[5][l]);
            let (mut f, mut t) = wing_force(part(&right), ax, h, cop, lever);
            let mut pw = right[6][l];
            if TWO {
                // The left wing is the mirror image: force (x, −y, z), torque −(x, −y, z).
                let (f1, t1) = wing_force(part(&left), ax, h, cop, lever);
                f = Vec3::new(f.x + f1.x, f.y - f1.y, f.z + f1.z);
                t = Vec3::new(t.x - t1.x, t.y + t1.y, t.z - t1.z);
                pw += left[6][l];
            }
            // Instants past the end (the padding) add nothing.
            let live = |x: f32| if l < n { x } else { 0.0 };
            for (a, x) in acc.iter_mut().zip([f.x, f.y, f.z, t.x, t.y, t.z, pw]) {
                a[l] += live(x);
            }
            acc[7][l] = acc[7][l].max(live(f.length()));
        }
    }
    let sum = |a: &[f32; LANES]| a.iter().sum::<f32>();
    Stroke {
        force: Vec3::new(sum(&acc[0]), sum(&acc[1]), sum(&acc[2])),
        torque: Vec3::new(sum(&acc[3]), sum(&acc[4]), sum(&acc[5])),
        power: sum(&acc[6]),
        peak: acc[7].iter().fold(0f32, |m, x| m.max(*x)),
    }
}

/// One combination on the loop specialised for its options (translational set, rotational
/// model, rotation rate): the only branch on options, taken once per combination.
#[inline(always)]
fn evaluate_dispatch(
    p: &Params<f32>,
    fourier: &Fourier<f32>,
    lay: &Layout,
    ctx: &mut Ctx,
    time_samples: usize,
) -> Summary<f32> {
    // As in the reference: unknown sets fall back to dickinson1999 and theory.
    let tr = match p.choice(Slot::Translational) {
        TRANS_WHITNEY_WOOD2010 => 1,
        TRANS_WANG2004 => 2,
        _ => 0,
    };
    let ro = match p.choice(Slot::Rotational) {
        ROT_CONSTANT => 1,
        ROT_MEASURED => 2,
        _ => 0,
    };
    let sp = p.choice(Slot::RotationRate) == RotationRate::Spanwise.index();
    match (tr, ro, sp) {
        (0, 0, false) => evaluate_body::<0, 0, false>(p, fourier, lay, ctx, time_samples),
        (0, 0, true) => evaluate_body::<0, 0, true>(p, fourier, lay, ctx, time_samples),
        (0, 1, false) => evaluate_body::<0, 1, false>(p, fourier, lay, ctx, time_samples),
        (0, 1, true) => evaluate_body::<0, 1, true>(p, fourier, lay, ctx, time_samples),
        (0, 2, false) => evaluate_body::<0, 2, false>(p, fourier, lay, ctx, time_samples),
        (0, 2, true) => evaluate_body::<0, 2, true>(p, fourier, lay, ctx, time_samples),
        (1, 0, false) => evaluate_body::<1, 0, false>(p, fourier, lay, ctx, time_samples),
        (1, 0, true) => evaluate_body::<1, 0, true>(p, fourier, lay, ctx, time_samples),
        (1, 1, false) => evaluate_body::<1, 1, false>(p, fourier, lay, ctx, time_samples),
        (1, 1, true) => evaluate_body::<1, 1, true>(p, fourier, lay, ctx, time_samples),
        (1, 2, false) => evaluate_body::<1, 2, false>(p, fourier, lay, ctx, time_samples),
        (1, 2, true) => evaluate_body::<1, 2, true>(p, fourier, lay, ctx, time_samples),
        (2, 0, false) => evaluate_body::<2, 0, false>(p, fourier, lay, ctx, time_samples),
        (2, 0, true) => evaluate_body::<2, 0, true>(p, fourier, lay, ctx, time_samples),
        (2, 1, false) => evaluate_body::<2, 1, false>(p, fourier, lay, ctx, time_samples),
        (2, 1, true) => evaluate_body::<2, 1, true>(p, fourier, lay, ctx, time_samples),
        (2, 2, false) => evaluate_body::<2, 2, false>(p, fourier, lay, ctx, time_samples),
        (2, 2, true) => evaluate_body::<2, 2, true>(p, fourier, lay, ctx, time_samples),
        _ => unreachable!("options are mapped to 0..=2 above"),
    }
}

/// One combination's stroke averages (`model::evaluate::<f32>`'s [`Summary`]).
#[inline(always)]
fn evaluate_body<const TR: usize, const RO: usize, const SP: bool>(
    p: &Params<f32>,
    fourier: &Fourier<f32>,
    lay: &Layout,
    ctx: &mut Ctx,
    time_samples: usize,
) -> Summary<f32> {
    let mut k = Consts::new(p);
    if model::collapses(&k) {
        k.collapse = lay.moments.map(|m| m.cast());
    }
    if k.collapse.is_none() {
        ctx.fill(lay, &k);
    }
    let poses_changed = ctx.poses_for(p, fourier, time_samples);
    ctx.sections_for(&k, poses_changed);
    let mut sums = std::mem::take(&mut ctx.sums);
    // The left wing only where there is one (`assemble` reads its sums only then).
    for (out, s) in sums.iter_mut().zip(&ctx.sections).take(k.wings.min(2)) {
        if let Some(m) = &k.collapse {
            collapsed_sums::<TR, RO, SP>(&k, m, s, out);
        } else {
            element_sums::<TR, RO, SP>(ctx, &k, s, out);
        }
        if k.rot_drag != 0.0 {
            let span = match &k.collapse {
                // c̄³ R I(x̂0) Σŵĉ³ and c̄³ R² I(x̂0) Σŵĉ³r̂ (a constant axis).
                Some(m) => {
                    let f = k.mean_chord.powi(3) * k.length * model::rotational_drag_chord(k.axis);
                    [f * m.c3, f * k.length * m.c3_r]
                }
                None => ctx.drag_span,
            };
            drag_sums(&k, span, s, out);
        }
    }
    ctx.sums = sums;
    let st = if k.wings == 2 {
        assemble::<true>(ctx, &k)
    } else {
        assemble::<false>(ctx, &k)
    };
    let right = &ctx.sections[0];
    let inv_n = 1.0 / time_samples as f32;
    Summary::from_stroke(&model::Stroke {
        p,
        force: st.force * inv_n,
        torque: st.torque * inv_n,
        power: st.power * inv_n,
        force_peak: st.peak,
        rate_peak: lane_max_abs(&right.rate_tip[..time_samples]),
        u_tip_mean: lane_sum(&right.u_tip[..time_samples]) * inv_n,
    })
}

/// Writes one output row ([`RowLayout::write`]).
#[inline(always)]
fn write_row(spec: &Spec, p: &Params<f32>, s: &Summary<f32>, out: &mut [f32]) {
    let axes = spec.axes.iter().map(|a| p[a.slot]);
    spec.layout().write(out, axes, &s.to_array());
}

/// A task: rows for `params` (one per row of `out`).
#[inline(always)]
fn task_body(spec: &Spec, lay: &Layout, fourier: &Fourier<f32>, first: u64, out: &mut [f32]) {
    let width = spec.layout().width();
    let mut ctx = Ctx::new(lay.n);
    for (i, row) in out.chunks_exact_mut(width).enumerate() {
        let p: Params<f32> = spec.params(first + i as u64).cast();
        let s = evaluate_dispatch(&p, fourier, lay, &mut ctx, spec.time_samples);
        write_row(spec, &p, &s, row);
    }
}

/// Rows of explicit points (`spec.axes.len()` values each, `Spec::params_of_point`) on all
/// cores, laid out by [`write_row`] like every other row.
pub fn point_rows(spec: &Spec, elements: &[Element], points: &[f64]) -> Vec<f32> {
    let d = spec.axes.len().max(1);
    let params: Vec<Params<f32>> = points
        .chunks_exact(d)
        .map(|u| spec.params_of_point(u).cast())
        .collect();
    rows_of_params(spec, elements, &params)
}

/// Rows of whole parameter vectors (rounded to f32) on all cores.
pub fn param_rows(spec: &Spec, elements: &[Element], params: &[Params<f64>]) -> Vec<f32> {
    let params: Vec<Params<f32>> = params.iter().map(|p| p.cast()).collect();
    rows_of_params(spec, elements, &params)
}

/// The rows of `params`, laid out by [`write_row`].
fn rows_of_params(spec: &Spec, elements: &[Element], params: &[Params<f32>]) -> Vec<f32> {
    let sums = evaluate_params(spec, elements, params);
    let width = spec.layout().width();
    let mut out = vec![0f32; params.len() * width];
    for ((p, s), row) in params.iter().zip(&sums).zip(out.chunks_exact_mut(width)) {
        write_row(spec, p, s, row);
    }
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
/// # Safety
/// The CPU must support AVX2 and FMA (checked by the caller).
unsafe fn task_avx2(
    spec: &Spec,
    lay: &Layout,
    fourier: &Fourier<f32>,
    first: u64,
    out: &mut [f32],
) {
    task_body(spec, lay, fourier, first, out)
}

fn task(spec: &Spec, lay: &Layout, fourier: &Fourier<f32>, first: u64, out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if wide() {
        // SAFETY: `wide()` checked AVX2 and FMA at run time.
        return unsafe { task_avx2(spec, lay, fourier, first, out) };
    }
    task_body(spec, lay, fourier, first, out)
}

/// True when the wide (AVX2 + FMA) loops run on this CPU.
pub fn wide() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// What the fast path runs as, for reports: "f32, AVX2+FMA, 8 lanes" or the baseline.
pub fn describe() -> String {
    format!(
        "f32, {} lanes, {}, {} threads",
        LANES,
        if wide() { "AVX2+FMA" } else { "baseline SIMD" },
        rayon::current_num_threads()
    )
}

/// Rows `start .. start + count` of a sweep on all cores (f32, [`RowLayout`] each).
pub fn rows(spec: &Spec, elements: &[Element], start: u64, count: u64) -> Vec<f32> {
    let lay = Layout::new(elements);
    let fourier = spec.fourier.cast::<f32>();
    let width = spec.layout().width();
    let mut out = vec![0f32; count as usize * width];
    out.par_chunks_mut(width * TASK_ROWS)
        .enumerate()
        .for_each(|(ti, chunk)| task(spec, &lay, &fourier, start + (ti * TASK_ROWS) as u64, chunk));
    out
}

/// The fast path as a backend (`--backend cpu`).
#[derive(Clone, Copy, Debug, Default)]
pub struct FastPath;

impl Backend for FastPath {
    fn info(&self) -> BackendInfo {
        BackendInfo::Cpu {
            precision: "f32".into(),
        }
    }

    fn dtype(&self) -> Dtype {
        Dtype::F32
    }

    fn device(&self) -> Device {
        Device::Cpu
    }

    fn chunk_rows(&self, _: RowLayout, cap: u64) -> u64 {
        cap
    }

    fn prepare<'a>(&'a self, spec: &'a Spec) -> Result<Box<dyn Job + 'a>, Error> {
        Ok(Box::new(FastJob {
            spec,
            elements: spec.elements(),
        }))
    }
}

/// [`FastPath`] prepared for one spec.
struct FastJob<'a> {
    spec: &'a Spec,
    elements: Vec<Element>,
}

impl Job for FastJob<'_> {
    fn range(&mut self, start: u64, count: u64) -> Result<Rows, Error> {
        Ok(Rows::F32(rows(self.spec, &self.elements, start, count)))
    }

    fn points(&mut self, points: &[f64]) -> Result<Rows, Error> {
        Ok(Rows::F32(point_rows(self.spec, &self.elements, points)))
    }

    fn params(&mut self, params: &[Params<f64>]) -> Result<Rows, Error> {
        Ok(Rows::F32(param_rows(self.spec, &self.elements, params)))
    }
}

/// Stroke averages of explicit parameter vectors (validation samples) on all cores.
pub fn evaluate_params(
    spec: &Spec,
    elements: &[Element],
    params: &[Params<f32>],
) -> Vec<Summary<f32>> {
    let lay = Layout::new(elements);
    let fourier = spec.fourier.cast::<f32>();
    params
        .par_chunks(TASK_ROWS)
        .flat_map_iter(|block| {
            let mut ctx = Ctx::new(lay.n);
            block
                .iter()
                .map(|p| eval_one(p, &fourier, &lay, &mut ctx, spec.time_samples))
                .collect::<Vec<_>>()
        })
        .collect()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
/// # Safety
/// The CPU must support AVX2 and FMA (checked by the caller).
unsafe fn eval_one_avx2(
    p: &Params<f32>,
    f: &Fourier<f32>,
    lay: &Layout,
    ctx: &mut Ctx,
    nt: usize,
) -> Summary<f32> {
    evaluate_dispatch(p, f, lay, ctx, nt)
}

fn eval_one(
    p: &Params<f32>,
    f: &Fourier<f32>,
    lay: &Layout,
    ctx: &mut Ctx,
    nt: usize,
) -> Summary<f32> {
    #[cfg(target_arch = "x86_64")]
    if wide() {
        // SAFETY: `wide()` checked AVX2 and FMA at run time.
        return unsafe { eval_one_avx2(p, f, lay, ctx, nt) };
    }
    evaluate_dispatch(p, f, lay, ctx, nt)
}
