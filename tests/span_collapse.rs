//! The exact span-moment collapse (`model::span_moment_sums`) against the blade-element loop
//! (`model::blade_elements`) in f64: where u0 = v_b + Ω_b × h = 0 the SD02 eq. 2–12 element sums
//! factorise into area moments, so both integrations must agree to round-off (≈ 1e-12 of each
//! output's Σ|contributions|), for every coefficient set and option, and the collapse must not
//! be taken where it is not exact (body translation, body rotation with a hinge offset, an axis
//! line). The f32 mirror (the kernel's arithmetic) must agree with the f64 reference within the
//! validation bound either way.

use flapsweep::backend::validate::{scale, Tolerance};
use flapsweep::core::kinematics::Fourier;
use flapsweep::core::model::{self, Consts, Integration, N_QUANTITIES};
use flapsweep::core::params::{Params, Slot};
use flapsweep::core::wing::{AxisLine, Wing};
use flapsweep::spec::Spec;

fn hover() -> Spec {
    Spec::hover_map()
}

/// Largest |collapsed − element loop| / S over the outputs.
fn worst(
    p: &Params<f64>,
    f: &Fourier<f64>,
    el: &[flapsweep::core::wing::Element],
    nt: usize,
) -> f64 {
    let (a, sa) = model::evaluate_with(p, f, el, nt, Integration::Auto);
    let (b, sb) = model::evaluate_with(p, f, el, nt, Integration::Elements);
    let (a, b) = (a.to_array(), b.to_array());
    let mut w = 0.0f64;
    for q in 0..N_QUANTITIES {
        let s = scale(q, &sb, b[q]).max(1e-300);
        w = w.max((a[q] - b[q]).abs() / s);
    }
    // The collapse's |contribution| sums bound the element loop's from above.
    assert!(sa.force >= sb.force * (1.0 - 1e-12), "{sa:?} {sb:?}");
    assert!(sa.torque >= sb.torque * (1.0 - 1e-12), "{sa:?} {sb:?}");
    assert!(sa.power >= sb.power * (1.0 - 1e-12), "{sa:?} {sb:?}");
    w
}

#[test]
fn collapse_equals_element_loop_for_every_option() {
    let spec = hover();
    let n = spec.combinations();
    let mut largest = 0.0f64;
    for wing in ["robofly", "drosophila", "mfi"] {
        for n_e in [16usize, 7] {
            let el = Wing::preset(wing).unwrap().elements(n_e, None);
            let mut checked = 0;
            for i in 0..40u64 {
                let mut p = spec.params((i * 7_919_993) % n);
                p[Slot::Translational] = (i % 3) as f64;
                p[Slot::Rotational] = ((i / 3) % 3) as f64;
                p[Slot::RotationRate] = ((i / 9) % 2) as f64;
                p[Slot::Torque] = ((i / 2) % 2) as f64;
                p[Slot::Wings] = if i % 5 == 4 { 1.0 } else { 2.0 };
                p[Slot::AddedMass] = if i % 7 == 6 { 0.0 } else { 1.0 };
                if i % 4 == 1 {
                    // A hinge offset without body rotation keeps u0 = 0.
                    p[Slot::HingeX] = 0.01;
                    p[Slot::HingeY] = -0.02;
                }
                if i % 4 == 2 {
                    // Body rotation about a hinge at the centre of mass keeps u0 = 0 too.
                    p[Slot::BodyYawRate] = 30.0;
                    p[Slot::BodyPitchRate] = -12.0;
                }
                let k = Consts::new(&p);
                assert!(
                    model::collapse_for(&k, &el).is_some(),
                    "case {i} must collapse"
                );
                let w = worst(&p, &spec.fourier, &el, spec.time_samples);
                assert!(
                    w < 1e-12,
                    "{wing} N_e={n_e} case {i}: collapse differs by {w:e} of S"
                );
                largest = largest.max(w);
                checked += 1;
            }
            assert_eq!(checked, 40);
        }
    }
    // The two integrations are different arithmetic: they agree to round-off, not bit for bit.
    assert!(largest > 0.0, "the collapse was not exercised");
    println!("largest |collapse − element loop| / S = {largest:e}");
}

#[test]
fn collapse_is_not_taken_where_it_is_not_exact() {
    let spec = hover();
    let el = spec.elements();
    let base = spec.params(12_345);
    // Body translation (forward flight), and body rotation with a hinge offset: u0 ≠ 0.
    let mut fwd = base;
    fwd[Slot::BodyVelocityX] = 0.05;
    let mut turn = base;
    turn[Slot::BodyYawRate] = 20.0;
    turn[Slot::HingeY] = -0.01;
    for p in [fwd, turn] {
        assert!(model::collapse_for(&Consts::new(&p), &el).is_none());
        let (a, _) = model::evaluate_with(&p, &spec.fourier, &el, 64, Integration::Auto);
        let (b, _) = model::evaluate_with(&p, &spec.fourier, &el, 64, Integration::Elements);
        assert_eq!(a, b, "Auto must run the element loop here");
    }
    // An axis line gives each element its own x̂0 (MFI eq. 8): no moments.
    let wing = Wing::preset("robofly").unwrap();
    let line = AxisLine::new(10.0, [0.0, -0.01]);
    let el_line = wing.elements(16, Some(&line));
    assert!(model::span_moments(&el_line).is_none());
    assert!(model::collapse_for(&Consts::new(&base), &el_line).is_none());
}

#[test]
fn collapsed_f32_mirror_is_within_the_validation_bound() {
    // The kernel's arithmetic (f32, collapsed) against the f64 element loop: the same bound
    // `validate` applies to the GPU.
    let spec = hover();
    let el = spec.elements();
    let f32f = spec.fourier.cast::<f32>();
    let factor = Tolerance::default().factor(2 * el.len(), spec.time_samples);
    for i in 0..60u64 {
        let p = spec.params((i * 22_801) % spec.combinations());
        let p = p.cast::<f32>().cast::<f64>();
        let (r, sc) = model::evaluate_with(
            &p,
            &spec.fourier,
            &el,
            spec.time_samples,
            Integration::Elements,
        );
        let (m, _) = model::evaluate(&p.cast::<f32>(), &f32f, &el, spec.time_samples);
        let (r, m) = (r.to_array(), m.to_array());
        for q in 0..N_QUANTITIES {
            let bound = factor * scale(q, &sc, r[q]);
            let err = (m[q] as f64 - r[q]).abs();
            assert!(
                err <= bound,
                "case {i} quantity {q}: err {err:e} > bound {bound:e}"
            );
        }
    }
}
