//! `flapsweep trim`'s engine: exact gradients from dual numbers against central differences for
//! every kinematics family and option set, the local optimum against a dense grid, the
//! multiplier against the slope of the optimal objective, the KKT residual, infeasibility.

use flapsweep::backend::reference::Reference;
use flapsweep::core::model::{self, QUANTITIES};
use flapsweep::spec::Spec;
use flapsweep::trim::{self, Problem, Settings};
use flapsweep::{BackendChoice, BackendKind, Plan, SweepRequest};
use std::path::Path;

fn spec(text: &str) -> Spec {
    Spec::parse(text, "trim-test.toml", Path::new(".")).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A Drosophila-sized wing in hover with `kinematics` (its swept axes free) and `extra` keys.
fn hover(kinematics: &str, extra: &str) -> String {
    format!(
        "[wing]\npreset = \"drosophila\"\n[kinematics]\n{kinematics}\n{extra}\n\
         [resolution]\ntime_samples = 24\nblade_elements = 6\n"
    )
}

/// The families, each with the slots it reads free (a range each; the Fourier family's angles
/// come from its table, so only its frequency is free).
const FAMILIES: &[(&str, &str)] = &[
    ("sinusoid", "family = \"sinusoid\"\nfrequency_hz = { from = 180, to = 240, steps = 2 }\nstroke_amplitude_deg = { from = 120, to = 160, steps = 2 }\nrotation_amplitude_deg = { from = 30, to = 50, steps = 2 }\ndeviation_amplitude_deg = { from = 5, to = 25, steps = 2 }\ndeviation_phase_deg = { from = 10, to = 80, steps = 2 }"),
    ("berman-wang", "family = \"berman-wang\"\nstroke_shape_k = { from = 0.2, to = 0.8, steps = 2 }\nrotation_shape_c_eta = { from = 1, to = 4, steps = 2 }\nalpha_mid_deg = { from = 30, to = 60, steps = 2 }\nrotation_phase = { from = -0.05, to = 0.08, steps = 2 }\nstroke_amplitude_deg = { from = 120, to = 160, steps = 2 }\nfrequency_hz = 200"),
    ("sane-dickinson", "family = \"sane-dickinson\"\nalpha_mid_deg = { from = 30, to = 60, steps = 2 }\nrotation_phase = { from = -0.05, to = 0.08, steps = 2 }\nrotation_duration = { from = 0.15, to = 0.3, steps = 2 }\nstroke_amplitude_deg = { from = 120, to = 160, steps = 2 }\nfrequency_hz = 200"),
    ("constant-rotation", "family = \"constant-rotation\"\ntip_speed_m_s = { from = 0.2, to = 0.4, steps = 2 }\nangular_velocity_rad_s = { from = 0.5, to = 1.5, steps = 2 }\nfrequency_hz = 0.5"),
    ("fourier", "family = \"fourier\"\nfourier = { terms = 2, phi_a0 = 1, phi_a = [70, 2], phi_b = [0, 3], theta_a = [4], theta_b = [1], psi_a0 = 2, psi_a = [3], psi_b = [45, 4] }\nfrequency_hz = { from = 180, to = 240, steps = 2 }"),
    ("two-actuator", "family = \"two-actuator\"\nvoltage_pp_v = { from = 40, to = 80, steps = 2 }\nactuator_phase_deg = { from = -40, to = 30, steps = 2 }\nfrequency_hz = 139"),
];

/// The option sets, as extra keys (the model's choices, deviation, body rotation and
/// translation, flight, centre of pressure), each with one more free slot where it has one.
const OPTIONS: &[&str] = &[
    "[model]\nrotational = \"theory\"\naxis = { from = 0.1, to = 0.4, steps = 2 }",
    "[model]\nrotational = \"sd2002-measured\"\nrotation_rate = \"alpha-dot\"",
    "[model]\ntranslational = \"whitney-wood2010\"\ntorque = \"centre-of-pressure\"\nadded_mass = false",
    "[model]\ntranslational = \"wang2004\"\nwings = 1",
    "[model]\ntranslational = \"dickinson-form\"\nlift_coefficients = [0.3, 1.5]\n\"drag_coefficients[1]\" = { from = -1.7, to = -1.3, steps = 2 }",
    "[body]\nbody_pitch_rate_deg_s = { from = 500, to = 1500, steps = 2 }\nhinge_x_m = 2e-4\nhinge_z_m = 3e-4",
    "[fluid]\nflight_speed_m_s = { from = 0.3, to = 1.0, steps = 2 }\n[body]\nstroke_plane_angle_deg = 20\nbody_angle_deg = 30",
];

/// ∂(output)/∂(free parameter) of the dual evaluation against a central difference of the
/// f64 reference (`model::evaluate::<f64>`) at a generic point of the box, for every output and
/// every free parameter: within 1e-6 of the output's scale (its gradient's and value's largest
/// magnitude). Points are away from the model's kinks (sign changes, the peaks' argmax, SD02
/// Table 1's knots), where the derivative is that of the branch taken.
#[test]
fn dual_gradients_match_central_differences_for_every_family_and_option_set() {
    let mut cases = 0;
    for (family, kin) in FAMILIES {
        for options in std::iter::once(&"").chain(OPTIONS) {
            let text = hover(kin, options);
            let s = spec(&text);
            let p = Problem::new(s.clone(), "power_mean", &[]).unwrap();
            let n = p.free.len();
            let z: Vec<f64> = (0..n)
                .map(|i| 0.31 + 0.37 * ((i as f64 * 0.618).fract()))
                .collect();
            let (_, duals) = p.outputs(&z).unwrap();
            let elements = s.elements();
            let f64_at = |z: &[f64]| {
                let params = p.params(z);
                model::evaluate(&params, &s.fourier, &elements, s.time_samples)
                    .0
                    .to_array()
            };
            let base = f64_at(&z);
            for (q, d) in QUANTITIES.iter().zip(&duals) {
                let i = QUANTITIES.iter().position(|x| x == q).unwrap();
                assert!(
                    (d.v - base[i]).abs() <= 1e-13 * base[i].abs().max(1e-300),
                    "{family} {options}: {} value",
                    q.name
                );
            }
            for j in 0..n {
                let h = 2e-6;
                let (mut up, mut dn) = (z.clone(), z.clone());
                up[j] += h;
                dn[j] -= h;
                let (fu, fd) = (f64_at(&up), f64_at(&dn));
                for (i, q) in QUANTITIES.iter().enumerate() {
                    let fdiff = (fu[i] - fd[i]) / (2.0 * h);
                    // The scale of the outputs of this unit (a mean lateral force that is 0 by
                    // symmetry is measured against the forces).
                    let of_unit = |unit: &str| {
                        (0..QUANTITIES.len())
                            .filter(|&k| QUANTITIES[k].unit == unit)
                            .flat_map(|k| duals[k].d[..n].iter().chain([&duals[k].v]))
                            .fold(0.0f64, |m, x| m.max(x.abs()))
                    };
                    // Torques that vanish by symmetry: against the forces times the wing length.
                    let scale = match q.unit {
                        "N m" => of_unit("N m").max(of_unit("N") * s.wing.length_m),
                        u => of_unit(u),
                    };
                    assert!(
                        (duals[i].d[j] - fdiff).abs() <= 1e-6 * scale,
                        "{family}, {options:?}: ∂{}/∂{} = {} by duals, {fdiff} by central differences",
                        q.name,
                        p.free[j].name(),
                        duals[i].d[j]
                    );
                }
            }
            cases += 1;
        }
    }
    assert_eq!(cases, FAMILIES.len() * (OPTIONS.len() + 1));
}

/// The hover trim's spec: stroke amplitude and α at mid-stroke free (a two-parameter box).
fn two_parameter(weight: &str) -> (Problem, f64) {
    let text = hover(
        "family = \"berman-wang\"\nfrequency_hz = 220\nstroke_shape_k = 0.01\nrotation_shape_c_eta = 2\n\
         stroke_amplitude_deg = { from = 60, to = 180, steps = 2 }\nalpha_mid_deg = { from = 10, to = 80, steps = 2 }",
        "",
    );
    let w: f64 = weight.parse().unwrap();
    let p = Problem::new(
        spec(&text),
        "power_mean",
        &[format!("vertical_force_mean = {weight}")],
    )
    .unwrap();
    (p, w)
}

fn settings(global: u64) -> Settings {
    Settings {
        global,
        starts: 4,
        ..Settings::default()
    }
}

/// On a two-parameter problem, trim's optimum is at least as good as the best feasible point
/// of a dense 317 × 317 grid (100,489 points on the f64 reference; feasible: carrying at least
/// the weight, which costs no less than carrying it exactly where the weight's multiplier is
/// positive), the grid's best is within its resolution of it (1 %), and the constraint holds
/// to 1e-8 relative.
#[test]
fn the_optimum_beats_a_dense_grid_and_meets_the_weight() {
    let (p, w) = two_parameter("1.2e-5");
    let t = trim::solve(&p, &Reference, &settings(1 << 10)).unwrap();
    let o = t.optimum.expect("an optimum");
    assert!(o.constraints[0].relative < 1e-8, "{:?}", o.constraints);
    assert!(o.constraints[0].multiplier > 0.0);
    assert!(o.kkt_residual < 1e-8);
    let n = 317;
    let mut grid = p.spec.clone();
    for a in &mut grid.axes {
        let (lo, hi) = (a.values[0], *a.values.last().unwrap());
        a.values = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect();
    }
    let request = SweepRequest {
        in_memory: true,
        ..SweepRequest::new(
            grid.clone(),
            "unused.npy".into(),
            BackendChoice::new(BackendKind::Reference, None),
        )
    };
    let rows = Plan::sweep(request)
        .unwrap()
        .open_and_run()
        .unwrap()
        .rows
        .unwrap();
    let rows = rows.as_f64();
    let layout = grid.layout();
    let col = |name: &str| layout.quantity(QUANTITIES.iter().position(|q| q.name == name).unwrap());
    let (lift, power) = (col("vertical_force_mean"), col("power_mean"));
    let best = rows
        .chunks(layout.width())
        .filter(|r| r[lift] >= w)
        .map(|r| r[power])
        .fold(f64::INFINITY, f64::min);
    println!("trim {} W, grid {best} W at W = {w} N", o.objective);
    assert!(
        o.objective <= best * (1.0 + 1e-9),
        "trim {} > grid {best}",
        o.objective
    );
    assert!(
        best <= o.objective * 1.01,
        "grid {best} far above trim {}",
        o.objective
    );
}

/// The weight constraint's multiplier is the slope of the optimal power against the weight,
/// re-solved at W(1 ± 10⁻³) from the optimum: equal to 1e-4 relative. Every local optimum's
/// KKT residual is below 1e-8.
#[test]
fn the_multiplier_is_the_slope_of_the_optimal_objective() {
    let (mut p, w) = two_parameter("1.0e-5");
    let t = trim::solve(&p, &Reference, &settings(1 << 10)).unwrap();
    for o in &t.local_optima {
        assert!(o.kkt_residual < 1e-8, "{}", o.kkt_residual);
        assert!(o.max_violation < 1e-8);
    }
    let o = t.optimum.unwrap();
    let lambda = o.constraints[0].multiplier;
    let warm = Settings {
        global: 0,
        starts: 1,
        warm: vec![o.z.clone()],
        ..Settings::default()
    };
    let mut at = |dw: f64| {
        p.constraints[0].shift = dw;
        trim::solve(&p, &Reference, &warm)
            .unwrap()
            .optimum
            .unwrap()
            .objective
    };
    let h = 1e-3 * w;
    let slope = (at(h) - at(-h)) / (2.0 * h);
    println!("multiplier {lambda} W/N, slope {slope} W/N");
    assert!(lambda > 0.0);
    assert!(
        (lambda - slope).abs() <= 1e-4 * slope.abs(),
        "{lambda} vs {slope}"
    );
}

/// A weight no point of the box can carry is reported as infeasible, with the largest vertical
/// force the box reaches (which no sample point exceeds) and where.
#[test]
fn an_infeasible_weight_is_reported_with_the_largest_force() {
    let (p, w) = two_parameter("1.0e-3");
    let t = trim::solve(&p, &Reference, &settings(1 << 10)).unwrap();
    assert!(t.optimum.is_none());
    let inf = t.infeasible.expect("reported infeasible");
    assert_eq!(inf.needed, w);
    assert!(inf.reached_lhs < w && inf.reached_lhs > 0.0);
    // No grid point lifts more.
    for i in 0..=50 {
        for j in 0..=50 {
            let q = p.evaluate(&[i as f64 / 50.0, j as f64 / 50.0]).unwrap();
            assert!(q.lhs[0] <= inf.reached_lhs * (1.0 + 1e-9));
        }
    }
    assert_eq!(inf.parameters.len(), 2);
}

/// Forward flight (`examples/trim-forward.toml` at 0.5 m/s, the stroke plane's tilt free): the
/// trim carries the weight and balances the body drag, whose value is ½ ρ V² S_b of the spec's
/// `body.drag_area_m2` (docs/MODEL.md §10), both to 1e-8 relative with a KKT residual below 1e-8.
#[test]
fn forward_flight_balances_the_body_drag() {
    let text = include_str!("../examples/trim-forward.toml")
        .replace("flight_speed_m_s = 0.0", "flight_speed_m_s = 0.5");
    assert!(
        text.contains("flight_speed_m_s = 0.5"),
        "the example's flight speed moved"
    );
    let weight = 1e-6 * trim::G;
    let p = Problem::new(
        spec(&text),
        "power_mean",
        &[
            format!("vertical_force_mean = {weight:e}"),
            "horizontal_force_mean = body_drag".into(),
        ],
    )
    .unwrap();
    let o = trim::solve(&p, &Reference, &settings(1 << 10))
        .unwrap()
        .optimum
        .expect("forward flight at 0.5 m/s has an optimum");
    let drag = 0.5 * 1.225 * 0.5 * 0.5 * 1.0e-6;
    let (w, d) = (&o.constraints[0], &o.constraints[1]);
    println!(
        "P = {} W, thrust {} N against drag {drag} N",
        o.objective, d.lhs
    );
    assert!((d.rhs - drag).abs() <= 1e-12 * drag, "{} vs {drag}", d.rhs);
    assert!((d.lhs - drag).abs() <= 1e-8 * drag, "{} vs {drag}", d.lhs);
    assert!(
        (w.lhs - weight).abs() <= 1e-8 * weight,
        "{} vs {weight}",
        w.lhs
    );
    assert!(o.kkt_residual < 1e-8, "{}", o.kkt_residual);
}
