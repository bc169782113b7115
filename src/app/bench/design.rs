//! The design workloads of `flapsweep bench`: every combination has its own kinematics (every
//! axis is kinematic), so no path can share kinematics,
//! poses or sections between combinations — the case of a design-space sweep.
//!
//! * **design: robofly** (`examples/bench-design.toml`): robofly in oil, one wing, Berman–Wang
//!   with Φ, α_mid, K and C_η swept, translational + rotational, 200 time samples × 16 blade
//!   elements, 100,000 combinations.
//! * **design: drosophila** (`examples/bench-design-drosophila.toml`): Drosophila in air, two
//!   wings, Berman–Wang, all terms, a body yaw rate, 128 time samples × 32 blade elements,
//!   12,480 combinations.
//!
//! Both hover (u0 = 0), so every path takes the span-moment collapse and the cost is per
//! instant. Each path is timed as in the parent module; the reference runs on all cores, as
//! `sweep --backend reference` does, so the ratios are at the same thread count. `auto` is
//! the backend `--backend auto` opens.
//!
//! # Flops, counted from the code
//! [`COUNT`] lists the f32 fast path's arithmetic per instant, per wing-instant and per blade
//! element (add, subtract, multiply, divide, square root: 1 each; compares, selects, |x|,
//! floor: 0), counted by hand from the functions named at this commit's code. `real::poly_tanh`
//! computes both its halves and selects one, so both count (≈ 41: the series 16, the
//! `poly_exp` branch 25). The fraction of the flop
//! limit is combinations/s × flops per combination ÷ the peak that [`peak_flops`] measures: a
//! loop of independent fused multiply-adds (2 flops each) in 8 f32 lanes (AVX2+FMA where the
//! fast path uses it, else separate multiply and add) on every rayon thread — lanes ×
//! FMA ports × frequency × cores, as this build reaches it.

use super::{
    fast, gpu_path, load, measurement, reference, through, BenchArgs, Measurement, Target,
};
use crate::backend::choice::Choice;
use crate::backend::fastpath;
use crate::backend::gpu::Gpu;
use crate::core::model::{self, Integration};
use crate::spec::Spec;
use std::time::Instant;

/// The design workloads: (name, file, spec text).
pub const WORKLOADS: [(&str, &str, &str); 2] = [
    (
        "design: robofly",
        "examples/bench-design.toml",
        include_str!("../../../examples/bench-design.toml"),
    ),
    (
        "design: drosophila",
        "examples/bench-design-drosophila.toml",
        include_str!("../../../examples/bench-design-drosophila.toml"),
    ),
];

/// What a count is per.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Per {
    /// Each time sample (shared by both wings).
    Instant,
    /// Each time sample of each wing.
    WingInstant,
    /// Each time sample of each wing in the span-moment collapse.
    Collapsed,
    /// Each blade element of each wing-instant (the element loop).
    Element,
}

/// The fast path's flops, counted from the code (module doc; a fused multiply-add counts as
/// two): (what, per, flops).
pub const COUNT: &[(&str, Per, u32)] = &[
    (
        "kinematics::angles, berman-wang: 3 harmonics (cosine and sine of one angle, real::poly_sin_cos_cyc: one reduction, ≈ 29 each), asinc(K cos) and asinc(K) (asin = atan2_pos + √ ≈ 26 each), tanh(C sin) and tanh C (real::poly_tanh, both halves ≈ 41 each), the jets",
        Per::Instant,
        338,
    ),
    (
        "model::pose: sine and cosine of φ, θ, ψ (one real::poly_sin_cos_cyc each, ≈ 29), ê_s, ĉ, n̂, ω_w, ω̇_w",
        Per::Instant,
        180,
    ),
    (
        "model::wing_section: u0, u1, du1 (6 cross products), A, B, Ȧ, Ḃ, ω_s, ω̇_s (12 dot products)",
        Per::WingInstant,
        156,
    ),
    (
        "model::tip: A, B, U_tip, its rounding level (model::terms2), α̇_tip",
        Per::WingInstant,
        43,
    ),
    (
        "fastpath::wing_force and the stroke sums: F, τ = h × F + M_c n̂ − M_n ĉ, Σ F, Σ τ, Σ P, |F| peak",
        Per::WingInstant,
        44,
    ),
    (
        "model::local_forces at r = 1 (√, one division, atan2_pos ≈ 22, dickinson1999 sin_cyc + cos_cyc ≈ 67, α̇U, signs at the rounding level) + fastpath::collapsed_sums (27)",
        Per::Collapsed,
        154,
    ),
    (
        "fastpath::element_sums body: A, B, Ȧ, Ḃ at r, model::terms2, model::local_forces (≈ 119), the four force terms, span moments and power",
        Per::Element,
        157,
    ),
];

/// Flops counted for `per` (the sum of its [`COUNT`] rows).
pub fn flops(per: Per) -> f64 {
    COUNT
        .iter()
        .filter(|(_, p, _)| *p == per)
        .map(|(_, _, f)| *f as f64)
        .sum()
}

/// Flops per combination of `spec`'s base combination on the fast path: per time sample, the
/// instant, and per wing the wing-instant plus the collapse or the element loop.
pub fn flops_per_combination(spec: &Spec) -> f64 {
    let p = spec.params(0).cast::<f32>();
    let k = model::Consts::new(&p);
    let wings = k.wings as f64;
    let span = if model::collapses(&k) {
        flops(Per::Collapsed)
    } else {
        spec.blade_elements as f64 * flops(Per::Element)
    };
    spec.time_samples as f64 * (flops(Per::Instant) + wings * (flops(Per::WingInstant) + span))
}

/// The measured f32 flop limit of this machine (module doc).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Peak {
    pub flops_per_s: f64,
    pub threads: usize,
    pub how: String,
}

/// Independent accumulators of the peak loop: enough to cover the FMA latency on 2 ports.
const CHAINS: usize = 12;

#[inline(always)]
fn fma_body(n: u64, fused: bool) -> f32 {
    let mut acc = [[1f32; 8]; CHAINS];
    let x = std::hint::black_box(0.999_999f32);
    let y = std::hint::black_box(1e-7f32);
    for _ in 0..n {
        for a in acc.iter_mut() {
            for l in a.iter_mut() {
                *l = if fused { l.mul_add(x, y) } else { *l * x + y };
            }
        }
    }
    acc.iter().flatten().sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fma_wide(n: u64) -> f32 {
    fma_body(n, true)
}

fn fma_loop(n: u64) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if fastpath::wide() {
        // SAFETY: wide() checked that the CPU has AVX2 and FMA.
        return unsafe { fma_wide(n) };
    }
    fma_body(n, false)
}

/// Measures the peak: the FMA loop on every rayon thread at once, best of 3.
pub fn peak_flops() -> Peak {
    use rayon::prelude::*;
    let threads = rayon::current_num_threads();
    let n = 4_000_000u64;
    let mut best = 0f64;
    for _ in 0..3 {
        let t = Instant::now();
        let s: f32 = (0..threads).into_par_iter().map(|_| fma_loop(n)).sum();
        std::hint::black_box(s);
        let flops = (threads as u64 * n * CHAINS as u64 * 8 * 2) as f64;
        best = best.max(flops / t.elapsed().as_secs_f64().max(1e-9));
    }
    Peak {
        flops_per_s: best,
        threads,
        how: format!(
            "measured: {CHAINS} independent chains of 8-lane f32 {} on {threads} threads, best of 3",
            if fastpath::wide() {
                "FMA (AVX2+FMA, 2 flops each)"
            } else {
                "multiply + add (baseline SIMD)"
            }
        ),
    }
}

/// The design workloads, parsed.
pub fn specs() -> Result<Vec<(&'static str, Spec)>, String> {
    WORKLOADS
        .iter()
        .map(|(name, file, text)| Ok((*name, load(text, file)?)))
        .collect()
}

/// The reference (all cores), the fast path and `auto` on each design workload. The GPU
/// adapters are measured by the parent's adapter loop.
pub fn cpu_measurements(
    a: &BenchArgs,
    specs: &[(&'static str, Spec)],
    progress: &dyn Fn(&str),
) -> Result<Vec<Measurement>, String> {
    let threads = rayon::current_num_threads();
    let auto = Choice::default().open()?;
    let mut ms = Vec::new();
    for (name, spec) in specs {
        progress(&format!("{name}: f64 reference, {threads} threads"));
        ms.push(measurement(
            name,
            "reference",
            format!("f64, {threads} threads, span-moment collapse"),
            spec,
            reference(a, spec, Integration::Auto)?,
        ));
        progress(&format!("{name}: CPU fast path"));
        ms.push(measurement(
            name,
            "cpu",
            fastpath::describe(),
            spec,
            fast(a, spec)?,
        ));
        progress(&format!("{name}: auto"));
        let t = through(a, &*auto.backend, spec)?;
        ms.push(measurement(name, "auto", auto.line.clone(), spec, t));
    }
    Ok(ms)
}

/// The GPU path on each design workload, for the parent's adapter loop.
pub fn gpu_measurements(
    a: &BenchArgs,
    g: &Gpu,
    label: &str,
    detail: &str,
    specs: &[(&'static str, Spec)],
    notes: &mut Vec<String>,
) -> Vec<Measurement> {
    let mut ms = Vec::new();
    for (name, spec) in specs {
        match gpu_path(a, g, spec) {
            Ok((r, k)) => {
                let mut m = measurement(name, label, detail.into(), spec, r);
                m.device_kernel_combinations_per_s = k;
                ms.push(m);
            }
            Err(e) => notes.push(format!("{label}: {name} failed: {e}")),
        }
    }
    ms
}

/// One path on one design workload, with its per-instant cost and its share of the peak.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub workload: String,
    pub path: String,
    pub combinations_per_s: f64,
    /// Core time per wing-instant: threads ÷ (combinations/s × time samples × wings).
    pub ns_per_wing_instant: f64,
    pub flops_per_combination: f64,
    /// combinations/s × flops per combination ÷ the peak (fast-path flops, for every path).
    pub fraction_of_peak: f64,
    pub ratio_to_reference: Option<f64>,
}

/// The design section of the record.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    pub peak: Peak,
    pub count: Vec<(String, Per, u32)>,
    pub rows: Vec<Row>,
}

/// The rows of every design measurement in `ms`.
pub fn report(ms: &[Measurement], specs: &[(&'static str, Spec)], peak: Peak) -> Report {
    let mut rows = Vec::new();
    for (name, spec) in specs {
        let f = flops_per_combination(spec);
        let p = spec.params(0);
        let wings = model::Consts::new(&p).wings as f64;
        for m in ms.iter().filter(|m| m.workload == *name) {
            rows.push(Row {
                workload: m.workload.clone(),
                path: m.path.clone(),
                combinations_per_s: m.combinations_per_s,
                ns_per_wing_instant: 1e9 * peak.threads as f64
                    / (m.combinations_per_s * spec.time_samples as f64 * wings),
                flops_per_combination: f,
                fraction_of_peak: m.combinations_per_s * f / peak.flops_per_s,
                ratio_to_reference: m.ratio_to_reference,
            });
        }
    }
    Report {
        peak,
        count: COUNT
            .iter()
            .map(|(w, p, f)| (w.to_string(), *p, *f))
            .collect(),
        rows,
    }
}

/// The targets on the design workloads: the fast path ≥ 10× the reference at the same
/// thread count, and `auto` no slower than the fastest explicit path within noise (its best
/// repetition reaches the fastest path's slowest).
pub fn targets(ms: &[Measurement]) -> Vec<Target> {
    let mut t = Vec::new();
    for (name, _, _) in WORKLOADS {
        let on = |p: &str| ms.iter().find(|m| m.workload == name && m.path == p);
        if let (Some(r), Some(c)) = (on("reference"), on("cpu")) {
            let x = c.combinations_per_s / r.combinations_per_s;
            t.push(Target {
                target: format!(
                    "CPU fast path ≥ 10× the f64 reference at the same thread count ({name})"
                ),
                measured: format!("{x:.1}×"),
                met: Some(x >= 10.0),
            });
        }
        let fastest = ms
            .iter()
            .filter(|m| m.workload == name && m.path != "auto" && m.path != "reference")
            .max_by(|a, b| a.combinations_per_s.total_cmp(&b.combinations_per_s));
        if let (Some(auto), Some(f)) = (on("auto"), fastest) {
            t.push(Target {
                target: format!(
                    "auto no slower than the fastest explicit path, within noise ({name})"
                ),
                measured: format!(
                    "auto {} (max {}) vs {} {} (min {})",
                    super::fmt_rate(auto.combinations_per_s),
                    super::fmt_rate(auto.combinations_per_s_max),
                    f.path,
                    super::fmt_rate(f.combinations_per_s),
                    super::fmt_rate(f.combinations_per_s_min)
                ),
                met: Some(auto.combinations_per_s_max >= f.combinations_per_s_min),
            });
        }
    }
    t
}

fn per_name(p: Per) -> &'static str {
    match p {
        Per::Instant => "instant",
        Per::WingInstant => "wing-instant",
        Per::Collapsed => "wing-instant, collapsed",
        Per::Element => "blade element",
    }
}

/// The design section as text (`markdown`: as tables).
pub fn render(r: &Report, markdown: bool) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    if markdown {
        let _ = writeln!(
            o,
            "\n## Design workloads (every combination has its own kinematics)\n"
        );
        let _ = writeln!(o, "`examples/bench-design.toml` and `examples/bench-design-drosophila.toml` (src/app/bench/design.rs). The reference runs on all cores, like the fast path: ratios at the same thread count. Flop limit: {:.3e} flop/s ({}). ns per wing-instant is core time (× {} threads).\n", r.peak.flops_per_s, r.peak.how, r.peak.threads);
        let _ = writeln!(
            o,
            "| workload | path | combinations/s | ns per wing-instant | × reference | flops per combination | of the flop limit |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    } else {
        let _ = writeln!(
            o,
            "\ndesign workloads (every combination has its own kinematics; reference on all cores)"
        );
        let _ = writeln!(
            o,
            "flop limit {:.3e} flop/s ({})",
            r.peak.flops_per_s, r.peak.how
        );
    }
    for w in &r.rows {
        let ratio = w
            .ratio_to_reference
            .map(|x| format!("{x:.2}"))
            .unwrap_or_default();
        if markdown {
            let _ = writeln!(
                o,
                "| {} | {} | {:.3e} | {:.0} | {} | {:.3e} | {:.2} % |",
                w.workload,
                w.path,
                w.combinations_per_s,
                w.ns_per_wing_instant,
                ratio,
                w.flops_per_combination,
                100.0 * w.fraction_of_peak
            );
        } else {
            let _ = writeln!(
                o,
                "  {:<20} {:<34} {:>10.3e} comb/s {:>7.0} ns/wing-instant ×ref {:>6} {:>6.2} % of flop limit",
                w.workload,
                w.path.chars().take(34).collect::<String>(),
                w.combinations_per_s,
                w.ns_per_wing_instant,
                ratio,
                100.0 * w.fraction_of_peak
            );
        }
    }
    if markdown {
        let _ = writeln!(
            o,
            "\nFlops of the fast path, counted from the code (src/app/bench/design.rs `COUNT`):\n"
        );
        let _ = writeln!(o, "| per | flops | what |");
        let _ = writeln!(o, "|---|---|---|");
        for (what, per, f) in &r.count {
            let _ = writeln!(o, "| {} | {f} | {what} |", per_name(*per));
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_workloads_parse_and_vary_the_kinematics_on_every_combination() {
        for (name, spec) in specs().expect("the design specs parse") {
            // Every axis is kinematic: consecutive combinations differ in their kinematics.
            assert!(!spec.axes.is_empty());
            for axis in &spec.axes {
                assert_eq!(axis.slot.info().section, "kinematics", "{name}");
            }
            let k = model::Consts::new(&spec.params(0));
            assert!(model::collapses(&k), "{name}: hover, the collapse");
            assert!(flops_per_combination(&spec) > 0.0);
        }
        let s = specs().unwrap();
        assert_eq!(s[0].1.combinations(), 100_000);
        // Robofly: one wing, 200 samples; Drosophila: two wings, 128 samples (collapsed both).
        let wing = flops(Per::WingInstant) + flops(Per::Collapsed);
        assert_eq!(
            flops_per_combination(&s[0].1),
            200.0 * (flops(Per::Instant) + wing)
        );
        assert_eq!(
            flops_per_combination(&s[1].1),
            128.0 * (flops(Per::Instant) + 2.0 * wing)
        );
    }
}
