//! The worked trim (`examples/trim-hover.toml`): the minimum-power hover of a Drosophila-sized
//! wing pair at 1 mg body mass over stroke amplitude, α at mid-stroke, C_η and frequency, its
//! force trace, and the power curve over body mass 0.5–2 mg (warm-started trims).

use super::Out;
use crate::app::plot;
use crate::backend::reference::Reference;
use crate::sampling::linspace;
use crate::spec::Spec;
use crate::trim::{self, Problem, Settings};

const SPEC: &str = include_str!("../../../examples/trim-hover.toml");
/// Body mass (mg) of the worked optimum, and the power curve's masses.
const MASS_MG: f64 = 1.0;
const CURVE: (f64, f64, usize) = (0.5, 2.0, 16);
/// The rotation-phase scan (cycles): the fifth parameter, enumerated because the stroke
/// averages are not smooth in it (see the README's text).
const PHASES: (f64, f64, usize) = (-0.1, 0.1, 11);
/// CH10's Drosophila kinematics (set E: Φ = 140°, ψ_m = 45° so α_mid = 45°, n = 212 Hz).
const SEEDS_KINEMATICS: [(&str, f64); 3] = [
    ("stroke_amplitude_deg", 140.0),
    ("alpha_mid_deg", 45.0),
    ("frequency_hz", 212.0),
];

fn weight(mg: f64) -> f64 {
    mg * 1e-6 * trim::G
}

pub(super) fn run(out: &mut Out) -> Result<(), String> {
    out.text("trim-hover.toml", SPEC)?;
    let spec = Spec::parse(SPEC, "trim-hover.toml", &out.dir)?;
    let require = [format!("vertical_force_mean = {:e}", weight(MASS_MG))];
    let problem = Problem::new(spec, "power_mean", &require).map_err(|e| e.to_string())?;
    let settings = Settings {
        global: 1 << 14,
        starts: 8,
        ..Settings::default()
    };
    let t = trim::solve(&problem, &Reference, &settings).map_err(|e| e.to_string())?;
    let o = t
        .optimum
        .clone()
        .ok_or("the worked trim found no optimum")?;

    let mut rows: Vec<Vec<String>> = o
        .parameters
        .iter()
        .map(|(n, v)| vec![n.clone(), format!("{v:e}"), "free".into()])
        .collect();
    rows.extend(
        o.outputs
            .iter()
            .map(|(n, v)| vec![n.clone(), format!("{v:e}"), "output".into()]),
    );
    rows.push(vec![
        "kkt_residual".into(),
        format!("{:e}", o.kkt_residual),
        "scaled".into(),
    ]);
    for c in &o.constraints {
        rows.push(vec![
            format!("multiplier: {}", c.text),
            format!("{:e}", c.multiplier),
            "W/N".into(),
        ]);
    }
    for b in &o.bounds {
        rows.push(vec![
            format!("bound {} {}", b.parameter, b.side),
            format!("{:e}", b.multiplier),
            "W per unit".into(),
        ]);
    }
    out.csv("optimum.csv", &["name", "value", "kind"], &rows)?;
    let optima: Vec<Vec<String>> = t
        .local_optima
        .iter()
        .map(|l| {
            std::iter::once(format!("{:e}", l.objective))
                .chain(std::iter::once(l.starts.to_string()))
                .chain(l.parameters.iter().map(|(_, v)| format!("{v:e}")))
                .collect()
        })
        .collect();
    let mut head = vec!["power_mean [W]", "starts"];
    head.extend(o.parameters.iter().map(|(n, _)| n.as_str()));
    out.csv("local-optima.csv", &head, &optima)?;

    // The optimum's trace: the spec with each free parameter set to its optimal value.
    let fixed: String = SPEC
        .lines()
        .map(|l| {
            match o
                .parameters
                .iter()
                .find(|(n, _)| l.starts_with(&format!("{n} = {{")))
            {
                Some((n, v)) => format!("{n} = {v:?}\n"),
                None => format!("{l}\n"),
            }
        })
        .collect();
    let csv = out.trace("optimum-trace", &fixed)?;
    let mut tr = plot::Trace::load(&csv)?;
    tr.title = "Minimum-power hover at 1 mg (Drosophila-sized wing)".into();
    let fig = out.path("optimum-trace.png");
    plot::traces(&[tr], &fig)?;

    // The power curve over body mass, each trim warm-started from the last.
    let (lo, hi, n) = CURVE;
    let masses = linspace(lo, hi, n);
    let base = weight(MASS_MG);
    let trims = trim::sequence(&problem, &Reference, &settings, &masses, |p, m| {
        p.constraints[0].shift = weight(m) - base;
    });
    let mut curve = Vec::new();
    let mut points = Vec::new();
    for (m, r) in masses.iter().zip(&trims) {
        let Ok(trim::Trim {
            optimum: Some(q), ..
        }) = r
        else {
            return Err(format!("the power curve: no optimum at {m} mg"));
        };
        let mut row = vec![
            format!("{m}"),
            format!("{:e}", q.objective),
            format!("{:e}", q.constraints[0].multiplier),
        ];
        row.extend(q.parameters.iter().map(|(_, v)| format!("{v:e}")));
        curve.push(row);
        points.push((*m, q.objective * 1e6));
    }
    let mut head = vec!["body_mass_mg", "power_mean [W]", "multiplier [W/N]"];
    head.extend(o.parameters.iter().map(|(n, _)| n.as_str()));
    out.csv("power-curve.csv", &head, &curve)?;
    let fig = out.path("power-curve.png");
    plot::lines(
        &plot::Lines {
            title: "Minimum hovering power against body mass",
            x_label: "body mass [mg]",
            y_label: "minimum mean aerodynamic power [µW]",
            series: vec![(
                "trim optimum".into(),
                points,
                plot::viridis(0.2),
                false,
                false,
            )],
        },
        &fig,
    )?;
    let scan = phase_scan(out, &problem, &settings, &o)?;
    out.text("README.md", &readme(&t, &o, &curve, &scan))
}

/// The best rotation phase of the scan and its trim, with the symmetric trim for comparison.
struct Scan {
    best: (f64, trim::Optimum),
}

/// A warm-started trim over the other four parameters at each rotation phase of [`PHASES`],
/// from the symmetric optimum: `rotation-phase-scan.csv` and `.png`.
fn phase_scan(
    out: &mut Out,
    problem: &Problem,
    settings: &Settings,
    o: &trim::Optimum,
) -> Result<Scan, String> {
    let slot = crate::core::params::Slot::by_name("rotation_phase")
        .ok_or("the parameter rotation_phase is not in the slot table")?;
    let (lo, hi, n) = PHASES;
    let phases = linspace(lo, hi, n);
    let from_symmetric = Settings {
        global: 0,
        starts: 1,
        warm: vec![o.z.clone()],
        ..settings.clone()
    };
    let trims = trim::sequence(problem, &Reference, &from_symmetric, &phases, |p, v| {
        p.spec.base[slot] = v
    });
    let (mut rows, mut points, mut best) = (Vec::new(), Vec::new(), None::<(f64, trim::Optimum)>);
    for (phase, r) in phases.iter().zip(trims) {
        let Ok(trim::Trim {
            optimum: Some(q), ..
        }) = r
        else {
            return Err(format!(
                "the rotation-phase scan: no optimum at {phase:.2} cycle"
            ));
        };
        let mut row = vec![
            format!("{phase:.2}"),
            format!("{:e}", q.objective),
            format!("{:e}", q.constraints[0].multiplier),
        ];
        row.extend(q.parameters.iter().map(|(_, v)| format!("{v:e}")));
        rows.push(row);
        points.push((*phase, q.objective * 1e6));
        if best.as_ref().is_none_or(|(_, b)| q.objective < b.objective) {
            best = Some((*phase, q));
        }
    }
    let mut head = vec!["rotation_phase", "power_mean [W]", "multiplier [W/N]"];
    head.extend(o.parameters.iter().map(|(n, _)| n.as_str()));
    out.csv("rotation-phase-scan.csv", &head, &rows)?;
    let fig = out.path("rotation-phase-scan.png");
    plot::lines(
        &plot::Lines {
            title: "Minimum hovering power at 1 mg against rotation timing",
            x_label: "rotation phase [cycle] (+ = advanced)",
            y_label: "minimum mean aerodynamic power [µW]",
            series: vec![(
                "trim optimum over the other four".into(),
                points,
                plot::viridis(0.6),
                false,
                false,
            )],
        },
        &fig,
    )?;
    Ok(Scan {
        best: best.ok_or("the rotation-phase scan is empty")?,
    })
}

fn readme(t: &trim::Trim, o: &trim::Optimum, curve: &[Vec<String>], scan: &Scan) -> String {
    let lambda = o.constraints[0].multiplier;
    let per_mg = lambda * 1e-6 * trim::G;
    let params: String = o
        .parameters
        .iter()
        .map(|(n, v)| {
            let seeds = SEEDS_KINEMATICS
                .iter()
                .find(|(k, _)| k == n)
                .map_or(String::new(), |(_, s)| {
                    format!(" (the seeds' Drosophila: {s})")
                });
            format!("| {n} | {v:.4}{seeds} |\n")
        })
        .collect();
    let bounds: String = if o.bounds.is_empty() {
        "No bound is active.".into()
    } else {
        o.bounds
            .iter()
            .map(|b| format!("`{}` rests at its {} bound {} (multiplier {:.3e} W per unit: widening the box there would lower the power).", b.parameter, b.side, b.value, b.multiplier))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let last = curve.last().map(|r| r[1].clone()).unwrap_or_default();
    let first = curve.first().map(|r| r[1].clone()).unwrap_or_default();
    format!(
        "# The minimum-power hover of a Drosophila-sized wing (`flapsweep trim`)\n\n\
Regenerate with `flapsweep reproduce trim-hover`. The spec is `trim-hover.toml` \
(examples/trim-hover.toml): the `drosophila` wing pair in air, Berman–Wang kinematics, the \
Whitney & Wood 2010 coefficients, constant C_rot = 1.55, added mass on, 64 time samples. The \
free parameters are its swept axes, with their bounds: {free}.\n\n\
Problem: minimise `power_mean` subject to `vertical_force_mean = {w:e}` N (1 mg × g). Global \
stage: {g} Sobol' points on the f64 reference; local stage: SQP with exact gradients from \
{starts} seeds, {evals} evaluations with gradients.\n\n\
## The optimum\n\n| parameter | optimum |\n|---|---|\n{params}\n\
Mean aerodynamic power {p:.4e} W ({pm:.2} µW, {ps:.1} W/kg of body mass). The weight \
constraint holds to {rel:.1e} relative; the KKT residual is {kkt:.1e}. {bounds}\n\n\
**Marginal power per unit weight.** The weight's Lagrange multiplier is {lambda:.4e} W/N: \
carrying one more micronewton costs {lmu:.3} µW, one more milligram {per_mg:.3e} W. It is \
the slope of the power curve below (checked by re-solving at W(1 ± 10⁻³) in tests/trim.rs). \
Since P/W at the optimum is {pw:.3} W/N, the multiplier over P/W = {ratio:.3} is the local \
exponent d ln P / d ln W (momentum theory for an actuator disc gives 1.5 at fixed disc area; \
here the kinematics adapt).\n\n\
**Distinct local optima.** {n_opt} distinct local optim{a} among the {starts} starts \
(`local-optima.csv`).\n\n\
**Against the seeds' kinematics.** CH10's Drosophila flaps at Φ = 140°, n = 212 Hz with \
ψ_m = 45° (α_mid = 45°). The optimum here is a wider, slower stroke at a lower mid-stroke \
angle of attack: in this quasi-steady model, power per lift falls as the stroke widens and α \
drops towards the best lift-to-drag ratio, until the stroke amplitude's bound holds it.\n\n\
**Rotation timing, the fifth parameter, is scanned.** With rotation_phase free, the stroke \
averages are not smooth: the rotational force acts along sign(B)·n̂ and the lift keeps the \
sign of the travel, both of which flip where α crosses 90° during the flip, and when that \
instant moves past a time sample the sampled mean jumps. A local method cannot converge to \
1e-8 across such jumps, so the spec fixes rotation_phase (0, symmetrical, for the optimum \
above) and `rotation-phase-scan.csv` / `.png` enumerate it instead: at each phase from {plo} \
to {phi} cycle ({pn} values), a trim over the other four, warm-started from the last. The \
best phase of the scan is {bp:+.2} cycle, at {bpow:.2} µW ({bdiff:+.1} % against symmetrical \
rotation), with {bparams}. {trend}\n\n\
## The power curve\n\n`power-curve.csv`, `power-curve.png`: minimum power from 0.5 mg \
({first} W) to 2 mg ({last} W), 16 trims each warm-started from the last, with the weight's \
multiplier and the optimal parameters at each mass.\n\n\
Files: `optimum.csv` (free parameters, every output, multipliers), `local-optima.csv`, \
`optimum-trace.csv` and `.png` (the optimum's force trace, as `flapsweep trace`), \
`power-curve.csv` and `.png`, `rotation-phase-scan.csv` and `.png`.\n",
        free = t
            .free
            .iter()
            .map(|(n, lo, hi)| format!("{n} {lo} … {hi}"))
            .collect::<Vec<_>>()
            .join(", "),
        w = o.constraints[0].rhs,
        g = t.global.evaluations,
        starts = 8,
        evals = t.local.evaluations,
        p = o.objective,
        pm = o.objective * 1e6,
        ps = o.objective / (MASS_MG * 1e-6),
        rel = o.constraints[0].relative,
        kkt = o.kkt_residual,
        lmu = lambda * 1e-6 * 1e6,
        pw = o.objective / o.constraints[0].rhs,
        ratio = lambda / (o.objective / o.constraints[0].rhs),
        n_opt = t.local_optima.len(),
        a = if t.local_optima.len() == 1 { "um" } else { "a" },
        plo = PHASES.0,
        phi = PHASES.1,
        pn = PHASES.2,
        bp = scan.best.0,
        trend = if scan.best.0 > 0.0 {
            "In this model, rotating the wing before the stroke reversal (advanced) lowers the power needed to carry the weight."
        } else if scan.best.0 < 0.0 {
            "In this model, rotating the wing after the stroke reversal (delayed) lowers the power needed to carry the weight."
        } else {
            "Symmetrical rotation is the best of the scan."
        },
        bpow = scan.best.1.objective * 1e6,
        bdiff = (scan.best.1.objective / o.objective - 1.0) * 100.0,
        bparams = scan
            .best
            .1
            .parameters
            .iter()
            .map(|(n, v)| format!("{n} = {v:.2}"))
            .collect::<Vec<_>>()
            .join(", "),
    )
}
