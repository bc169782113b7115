//! The rotational drag (docs/MODEL.md eq. 7.4): a plate pitching at ω_s about its rotation axis
//! meets a normal force −½ C_rd ρ |ω_s| ω_s ∬ x|x| dA (Andersen, Pesavento & Wang 2005;
//! Whitney & Wood 2010), per blade element ½ C_rd ρ |ω_s| ω_s c³ I(x̂0) dr along n̂ with
//! I(x̂0) = ∫ ξ|ξ| dξ from −x̂0 to 1 − x̂0. Its exact properties (the chord integral, zero
//! without rotation, odd in ω_s, the sign of a damping force, the measured axis), its collapse
//! against the element loop, the free scale on the theoretical C_rot, and that with both at
//! their defaults the model is the one without them, bit for bit. (Parity of the fast path and
//! the kernel: tests/fastpath.rs and tests/gpu_parity.rs; recovery by `fit`: tests/fit.rs.)

use flapsweep::backend::validate::scale;
use flapsweep::core::model::{self, Consts, Integration, Section, N_QUANTITIES};
use flapsweep::core::params::{Params, Slot};
use flapsweep::core::wing::{AxisLine, Element, Wing};
use flapsweep::spec::Spec;

fn hover() -> Spec {
    Spec::hover_map()
}

#[test]
fn chord_integral_is_the_quadrature_of_x_abs_x() {
    // Midpoint rule on ∫ ξ|ξ| dξ over [−x̂0, 1 − x̂0] (exact to O(h²) away from the kink).
    let n = 200_000;
    for x0 in [-0.5, 0.0, 0.1, 0.25, 0.5, 0.7, 1.0, 1.4] {
        let h = 1.0 / n as f64;
        let q: f64 = (0..n)
            .map(|i| {
                let xi = -x0 + (i as f64 + 0.5) * h;
                xi * xi.abs() * h
            })
            .sum();
        let i = model::rotational_drag_chord(x0);
        assert!((i - q).abs() < 1e-9, "x̂0 = {x0}: {i} vs quadrature {q}");
        // Odd about mid-chord: I(1 − x̂0) = −I(x̂0).
        assert!((model::rotational_drag_chord(1.0 - x0) + i).abs() < 1e-15);
    }
    assert_eq!(model::rotational_drag_chord(0.0), 1.0 / 3.0);
    assert_eq!(model::rotational_drag_chord(0.5), 0.0);
    assert_eq!(model::rotational_drag_chord(1.0), -1.0 / 3.0);
}

/// A section with both the translational and the rotational parts of the motion.
fn section(omega_span: f64) -> Section<f64> {
    Section {
        a0: 0.013,
        a1: 0.41,
        b0: -0.02,
        b1: 0.93,
        da0: 0.1,
        da1: -0.7,
        db0: 0.05,
        db1: 0.3,
        omega_span,
        omega_span_dot: 2.1,
    }
}

fn consts(c_rd: f64, axis: f64) -> Consts<f64> {
    let mut p = hover().base;
    p[Slot::RotationalDragCoefficient] = c_rd;
    p[Slot::Axis] = axis;
    Consts::new(&p)
}

#[test]
fn it_vanishes_without_rotation_is_odd_in_omega_and_damps() {
    let el = hover().elements();
    for axis in [0.0, 0.25, 0.5, 0.8] {
        let k = consts(2.7, axis);
        let drag = |w: f64| model::blade_elements(&k, &section(w), 0.3, &el).drag_n;
        assert_eq!(drag(0.0), 0.0, "no rotation, no rotational drag");
        for w in [0.3, 1.7, -4.0] {
            // |ω|ω is odd exactly, so is each element's term and their sum.
            assert_eq!(drag(-w), -drag(w), "axis {axis}, ω_s = {w}");
            // The closed form: ½ C_rd ρ |ω| ω Σ c³ I(x̂0) dr (the translation does not enter).
            let s_rd: f64 = el
                .iter()
                .map(|e| {
                    let c = e.c_hat * k.mean_chord;
                    c * c * c * model::rotational_drag_chord(axis) * e.w_hat * k.length
                })
                .sum();
            let want = 0.5 * 2.7 * k.rho * w.abs() * w * s_rd;
            assert!((drag(w) - want).abs() <= 1e-14 * want.abs().max(1e-300));
            // A damping force: a point x behind the axis (x along −ĉ) moves at −x ω_s n̂, so
            // the chord behind an axis ahead of mid-chord (x̂0 < ½) drags it along +ω_s n̂,
            // and with the axis behind mid-chord the leading part wins.
            let expect = if axis < 0.5 {
                w.signum()
            } else if axis > 0.5 {
                -w.signum()
            } else {
                0.0
            };
            assert_eq!(drag(w).signum() * expect.abs(), expect, "axis {axis}");
        }
    }
    // Off (C_rd = 0): exactly zero, whatever the rotation.
    let k = consts(0.0, 0.25);
    assert_eq!(
        model::blade_elements(&k, &section(3.0), 0.3, &el).drag_n,
        0.0
    );
}

/// Largest |collapsed − element loop| / S over the outputs.
fn worst(p: &Params<f64>, s: &Spec, el: &[Element]) -> f64 {
    let (a, _) = model::evaluate_with(p, &s.fourier, el, s.time_samples, Integration::Auto);
    let (b, sb) = model::evaluate_with(p, &s.fourier, el, s.time_samples, Integration::Elements);
    let (a, b) = (a.to_array(), b.to_array());
    (0..N_QUANTITIES)
        .map(|q| (a[q] - b[q]).abs() / scale(q, &sb, b[q]).max(1e-300))
        .fold(0.0, f64::max)
}

#[test]
fn collapse_equals_element_loop_with_rotational_drag() {
    let spec = hover();
    let n = spec.combinations();
    let mut largest = 0.0f64;
    for wing in ["robofly", "drosophila", "mfi"] {
        let el = Wing::preset(wing).unwrap().elements(13, None);
        for i in 0..30u64 {
            let mut p = spec.params((i * 7_919_993) % n);
            p[Slot::RotationalDragCoefficient] = [3.1, -1.4, 0.6][(i % 3) as usize];
            p[Slot::Axis] = [0.0, 0.25, 0.62, 1.1][(i % 4) as usize];
            p[Slot::Rotational] = ((i / 3) % 3) as f64;
            p[Slot::RotationRate] = ((i / 9) % 2) as f64;
            p[Slot::Torque] = ((i / 2) % 2) as f64;
            p[Slot::Wings] = if i % 5 == 4 { 1.0 } else { 2.0 };
            if i % 4 == 2 {
                p[Slot::BodyYawRate] = 30.0;
            }
            assert!(model::collapse_for(&Consts::new(&p), &el).is_some());
            let w = worst(&p, &spec, &el);
            assert!(w < 1e-12, "{wing} case {i}: collapse differs by {w:e} of S");
            largest = largest.max(w);
        }
    }
    assert!(largest > 0.0, "the collapse was not exercised");
}

#[test]
fn the_term_changes_every_force_output_and_a_measured_axis_matters() {
    let spec = hover();
    let el = spec.elements();
    let mut p = spec.params(4321);
    let (off, _) = model::evaluate(&p, &spec.fourier, &el, spec.time_samples);
    p[Slot::RotationalDragCoefficient] = 2.0;
    let (on, _) = model::evaluate(&p, &spec.fourier, &el, spec.time_samples);
    assert_ne!(off.to_array(), on.to_array());
    // A measured axis (an axis line: x̂0 per element) gives another S_RD than the constant
    // `model.axis`, and the drag force follows it.
    let line = AxisLine::new(10.0, [0.0, -0.01]);
    let el_line = Wing::preset("robofly").unwrap().elements(16, Some(&line));
    let el_const = Wing::preset("robofly").unwrap().elements(16, None);
    let k = Consts::new(&p);
    let s = section(1.3);
    let a = model::blade_elements(&k, &s, 0.3, &el_line).drag_n;
    let b = model::blade_elements(&k, &s, 0.3, &el_const).drag_n;
    let want: f64 = el_line
        .iter()
        .map(|e| {
            let c = e.c_hat * k.mean_chord;
            0.5 * 2.0
                * k.rho
                * 1.3
                * 1.3
                * c
                * c
                * c
                * model::rotational_drag_chord(e.x0_hat)
                * e.w_hat
                * k.length
        })
        .sum();
    assert!((a - want).abs() <= 1e-14 * want.abs());
    assert!((a - b).abs() > 1e-3 * b.abs(), "{a} vs {b}");
}

#[test]
fn defaults_are_the_model_without_the_new_terms_bit_for_bit() {
    // rotational_drag_coefficient = 0 and rotational_theory_scale = 1 (the defaults) leave
    // every output of every option as it was: the drag adds nothing (not even +0) and the
    // scale multiplies by exactly 1.
    let spec = hover();
    assert_eq!(spec.base[Slot::RotationalDragCoefficient], 0.0);
    assert_eq!(spec.base[Slot::RotationalTheoryScale], 1.0);
    let el = spec.elements();
    for i in 0..12u64 {
        let mut p = spec.params(i * 104_729 % spec.combinations());
        p[Slot::Rotational] = (i % 3) as f64;
        p[Slot::BodyVelocityX] = if i % 2 == 0 { 0.0 } else { 0.03 };
        let k = Consts::new(&p);
        let (_, w) = model::instant(&p, &k, &spec.fourier, &el, 0.37 * i as f64);
        for wi in &w {
            assert_eq!(wi.sums.drag_n, 0.0);
            let sum = wi.trans + wi.rot + wi.added;
            assert_eq!(
                [wi.force.x, wi.force.y, wi.force.z].map(f64::to_bits),
                [sum.x, sum.y, sum.z].map(f64::to_bits)
            );
        }
    }
}

#[test]
fn theory_scale_scales_the_theoretical_rotational_force() {
    let spec = hover();
    let el = spec.elements();
    let mut p = spec.params(777);
    p[Slot::Rotational] = 0.0; // theory
    p[Slot::BodyVelocityX] = 0.02; // the element loop
    for axis in [0.1, 0.4] {
        p[Slot::Axis] = axis;
        let rot = |scale: f64| {
            let mut q = p;
            q[Slot::RotationalTheoryScale] = scale;
            let k = Consts::new(&q);
            model::instant(&q, &k, &spec.fourier, &el, 0.9).1[0].rot
        };
        let (one, s) = (rot(1.0), rot(1.37));
        assert!(one.length() > 0.0);
        assert!((s - one * 1.37).length() <= 1e-14 * s.length());
        assert_eq!(rot(0.0).length(), 0.0);
    }
}
