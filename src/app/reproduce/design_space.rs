//! The worked example of a design-space exploration (`examples/design-space.toml`): a
//! Drosophila-sized wing in hover, reduced as it streams to the lift–power Pareto front, the 20
//! designs of most lift per power and a summary, with the Sobol' indices of mean lift and power.

use super::Out;
use crate::app::plot;
use crate::backend::choice::Choice;
use crate::backend::Kind;
use crate::plan::{Plan, SensitivityRequest, SweepRequest};
use crate::reduce::sensitivity;
use crate::spec::Spec;

const SPEC: &str = include_str!("../../../examples/design-space.toml");
/// Base points of the Sobol' indices.
const SOBOL_N: u64 = 1 << 11;

pub(super) fn run(out: &mut Out) -> Result<(), String> {
    out.text("design-space.toml", SPEC)?;
    let spec = Spec::parse(SPEC, "design-space.toml", &out.dir)?;
    let reference = Choice::new(Kind::Reference, None);
    let reduced = Plan::sweep(SweepRequest {
        out: Some(out.dir.clone()),
        ..SweepRequest::new(spec.clone(), out.dir.clone(), reference.clone())
    })
    .map_err(crate::Error::from)
    .and_then(|p| p.open_and_run())?;
    out.files.extend(reduced.files);
    let reducer = reduced.reducer.expect("a reduced run's reducer");

    // The figure: the README's `flapsweep plot answers/pareto.csv --x min:power_mean --y
    // max:lift_mean`, the front over the kept designs it was chosen from.
    let n = spec.combinations();
    plot::run(plot::PlotArgs {
        input: vec![out.dir.join("pareto.csv")],
        x: Some("min:power_mean".into()),
        y: Some("max:lift_mean".into()),
        z: None,
        at: vec![],
        title: None,
        out: out.path("pareto.png"),
        figure: plot::FigureArgs::default(),
    })?;

    // Sobol' indices of mean lift and mean power.
    let acc = Plan::sensitivity(SensitivityRequest {
        spec: spec.clone(),
        outputs: vec!["lift_mean".into(), "power_mean".into()],
        n: SOBOL_N,
        second_order: false,
        batches: 16,
        evaluations: None,
        force: false,
        backend: reference,
    })
    .map_err(crate::Error::from)
    .and_then(|p| p.open_and_run())?
    .sobol
    .expect("a sensitivity run's sums");
    let mut table = Vec::new();
    let mut sentences = Vec::new();
    let mut bars = Vec::new();
    for (k, name) in ["lift_mean", "power_mean"].iter().enumerate() {
        let sensitivity::Estimates { first, total, .. } = acc.estimates(k);
        bars.push((*name, first.clone(), total.clone()));
        let mut order: Vec<usize> = (0..spec.axes.len()).collect();
        order.sort_by(|a, b| total[*b].value.total_cmp(&total[*a].value));
        for (i, a) in spec.axes.iter().enumerate() {
            let f = |x: f64| format!("{x:.4}");
            table.push(vec![
                name.to_string(),
                a.name().to_string(),
                f(first[i].value),
                f(first[i].low),
                f(first[i].high),
                f(total[i].value),
                f(total[i].low),
                f(total[i].high),
            ]);
        }
        let top = spec.axes[order[0]].name();
        let second = spec.axes[order[1]].name();
        let small: Vec<&str> = order
            .iter()
            .filter(|&&i| total[i].high < 0.05)
            .map(|&i| spec.axes[i].name())
            .collect();
        let inter: f64 = (0..spec.axes.len())
            .map(|i| total[i].value - first[i].value)
            .sum();
        sentences.push(format!(
            "- `{name}`: `{top}` (ST = {:.2}) and `{second}` (ST = {:.2}) matter most; {}; Σ(ST − S1) = {inter:.2} is the part of the variance due to parameters acting together (counted once per parameter involved).",
            total[order[0]].value,
            total[order[1]].value,
            if small.is_empty() {
                "every parameter has ST ≥ 0.05".to_string()
            } else {
                format!("`{}` hardly matter{} (ST < 0.05 at the 95 % bound)", small.join("`, `"), if small.len() == 1 { "s" } else { "" })
            },
        ));
    }
    out.csv(
        "sobol.csv",
        &[
            "output",
            "parameter",
            "S1",
            "S1_low",
            "S1_high",
            "ST",
            "ST_low",
            "ST_high",
        ],
        &table,
    )?;
    let names: Vec<&str> = spec.axes.iter().map(|a| a.name()).collect();
    let panels: Vec<plot::SobolPanel> = bars
        .iter()
        .map(|(output, first, total)| plot::SobolPanel {
            output,
            first,
            total,
        })
        .collect();
    let title = format!("Sobol' indices of the design space (N = {SOBOL_N}, 95 % intervals)");
    let fig = out.path("sobol.png");
    plot::sobol(
        &plot::SobolBars {
            title: &title,
            parameters: &names,
            panels: &panels,
        },
        &fig,
        "sobol.png",
    )?;
    let hover = reducer.kept_rows();
    out.text(
        "README.md",
        &format!(
            "# Exploring a design space: a Drosophila-sized wing in hover\n\n\
Regenerate with `flapsweep reproduce design-space` (the f64 reference backend).\n\n\
`design-space.toml` sweeps {n} designs of a Drosophila-sized wing (R = 2.5 mm) in air at 218 Hz \
over stroke amplitude, α at mid-stroke, rotation phase, K, C_η and the rotation axis. Its \
`[output]` table reduces the sweep as it streams (no dense map is written):\n\n\
- `kept.csv`: the {hover} designs with mean lift above 8 µN (0.8 mg or more) and \
positive power (`keep`);\n\
- `pareto.csv`, `pareto.png`: the exact lift–power Pareto front of those designs ({} points), over \
the kept designs in grey;\n\
- `top.csv`: the 20 designs of most lift per power among them;\n\
- `summary.json`: each output's range, mean and std, and its marginal mean and max per axis value;\n\
- `sobol.csv`, `sobol.png`: Sobol' indices of mean lift and mean power over the swept ranges \
(N = {SOBOL_N}, {} evaluations; 95 % intervals from 16 batches).\n\n\
What the Sobol' indices say:\n\n{}\n",
            reducer.front_points().len(),
            SOBOL_N * (spec.axes.len() as u64 + 2),
            sentences.join("\n")
        ),
    )?;
    Ok(())
}
