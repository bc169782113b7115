//! Cross-validation of the f32 paths (GPU kernel, CPU mirror) against the f64 reference.
//!
//! # The tolerance
//! Each output is a mean over N_t time samples of sums over N_e blade elements (× 2 wings) of
//! per-element contributions. In f32 with unit roundoff u = 2⁻²⁴, recursive summation of m
//! terms has a forward error ≤ (m − 1)·u·Σ|terms| (Higham, *Accuracy and Stability*, §4.2),
//! and each contribution, a product of O(30) roundings, carries ≤ 30u of its own size. The
//! transcendental functions add their own error. WGSL (after Vulkan) specifies sin and cos only
//! to 2⁻¹¹ absolute and atan2 to 4096 ULP — lavapipe does use that freedom (≈ 4·10⁻⁴) — so the
//! kernel evaluates sin, cos, atan and asin with its own polynomials (`real::poly_sin_cos_cyc`,
//! `real::poly_atan_ratio`: truncation < 2·10⁻⁹, below f32's ulp), the same ones the CPU f32
//! mirror runs, and so are tanh and e^x (`real::poly_tanh`, `real::poly_exp`). The built-ins
//! left are sqrt (≤ 2.5 ULP) and exp/log (log-axis sampling only): δ = 64u covers each
//! function value. Each contribution depends on at most a dozen such values with a
//! unit-bounded sensitivity relative to its own size (16 paths). So for an output whose
//! reference run accumulates S = Σ|contributions| (computed alongside in f64):
//!
//!   bound = [(N_e + N_t + 2 + 30)·u + 16·64u] · S
//!
//! For the peak force the same with S at the peak instant; for ω̂ and Re (ratios of single
//! values) S is the value itself. The report gives the worst observed error as a fraction of
//! this bound (pass: ≤ 1), and, separately, how far the GPU is from the CPU f32 mirror of the
//! same kernel in ULPs of each output's scale S (the two use the same formulas in the same
//! order and differ only by the libraries' sqrt and fused operations). That is a few ULP
//! for every output but ω̂_peak, which at a symmetric stroke reversal is a ratio of vanishing
//! quantities: there the two f32 paths each stay within the bound but can sit on opposite
//! sides of the reference, hundreds of ULP of S apart (tests/gpu_parity.rs states the bounds).

use crate::backend::{gpu, Backend, BackendInfo, Error};
use crate::core::model::{self, ErrorScale, Quantity, Scales, N_QUANTITIES, QUANTITIES};
use crate::core::params::{check, Params, Slot};
use crate::core::wing::Element;
use crate::io::sidecar::ToleranceRecord;
use crate::sampling::pcg::unit_hash;
use crate::spec::Spec;
use std::fmt::Write as _;

const U: f64 = 1.0 / 16_777_216.0; // 2⁻²⁴
const TRIG_ABS: f64 = 64.0 / 16_777_216.0; // 64u: the worst built-in left (tanh)

/// The error model's constants (see the module doc).
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    pub unit_roundoff: f64,
    pub ops_per_term: f64,
    pub trig_abs_error: f64,
    pub trig_paths: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            unit_roundoff: U,
            ops_per_term: 30.0,
            trig_abs_error: TRIG_ABS,
            trig_paths: 16.0,
        }
    }
}

impl Tolerance {
    /// The relative factor multiplying S for sums of `n_e` elements over `n_t` samples.
    pub fn factor(&self, n_e: usize, n_t: usize) -> f64 {
        (n_e as f64 + n_t as f64 + 2.0 + self.ops_per_term) * self.unit_roundoff
            + self.trig_paths * self.trig_abs_error
    }
    /// The bound as outputs record it.
    pub fn describe(&self) -> ToleranceRecord {
        ToleranceRecord {
            bound: "[(N_e + N_t + 2 + ops)·u + paths·δ_trig] · Σ|contributions|".into(),
            u: self.unit_roundoff,
            ops: self.ops_per_term,
            delta_trig: self.trig_abs_error,
            paths: self.trig_paths,
            reference: "f64 CPU path (model::evaluate::<f64>)".into(),
        }
    }
}

/// The scale S of quantity `q` (index into [`QUANTITIES`]) for one combination: the sum of
/// |contributions| its [`ErrorScale`] names, or `value` itself.
pub fn scale(q: usize, s: &Scales, value: f64) -> f64 {
    match QUANTITIES[q].scale {
        ErrorScale::Force => s.force,
        ErrorScale::ForcePeak => s.force_peak,
        ErrorScale::Torque => s.torque,
        ErrorScale::Power => s.power,
        ErrorScale::OmegaHat => s.omega_hat,
        ErrorScale::Value => value.abs(),
    }
}

/// One checked combination.
#[derive(Clone, Debug)]
pub struct Case {
    pub label: String,
    pub params: Params<f64>,
    pub reference: [f64; N_QUANTITIES],
    pub scales: Scales,
    pub tested: [f64; N_QUANTITIES],
    pub mirror: [f64; N_QUANTITIES],
    pub valid: bool,
}

/// The outcome of a validation run.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub backend: String,
    pub cases: Vec<Case>,
    pub checked: u64,
    pub failures: u64,
    /// Worst |tested − reference| / bound per quantity, and the case it came from.
    pub worst_fraction: [(f64, usize); N_QUANTITIES],
    /// Worst |tested − mirror| in ULPs of the scale per quantity.
    pub worst_ulps: [f64; N_QUANTITIES],
    pub factor: f64,
}

impl Report {
    pub fn passed(&self) -> bool {
        self.failures == 0
    }

    /// Accounts one checked combination against the bound `self.factor × S`: each of its values
    /// fails when the combination is invalid (a non-finite output) or its error exceeds the
    /// bound — or is not a number at all (a NaN reference or result fails, it never passes by
    /// comparing false).
    pub fn record(&mut self, case: Case) {
        let ci = self.cases.len();
        for q in 0..N_QUANTITIES {
            self.checked += 1;
            let sc_q = scale(q, &case.scales, case.reference[q]);
            let bound = self.factor * sc_q;
            let err = (case.tested[q] - case.reference[q]).abs();
            let frac = if bound > 0.0 {
                err / bound
            } else if err > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if !case.valid || frac.is_nan() || frac > 1.0 {
                self.failures += 1;
            }
            if frac > self.worst_fraction[q].0
                || (frac.is_nan() && !self.worst_fraction[q].0.is_nan())
            {
                self.worst_fraction[q] = (frac, ci);
            }
            let ulp = 2f64.powi(-23) * sc_q;
            if ulp > 0.0 {
                let d = (case.tested[q] - case.mirror[q]).abs() / ulp;
                if d > self.worst_ulps[q] || d.is_nan() {
                    self.worst_ulps[q] = d;
                }
            }
        }
        self.cases.push(case);
    }

    /// The worst error over all quantities as a fraction of its bound.
    pub fn worst(&self) -> f64 {
        // NaN-propagating: an undefined error is the worst there is.
        self.worst_fraction.iter().map(|w| w.0).fold(0.0, |a, b| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        })
    }

    pub fn render(&self, worst_n: usize) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "validated {} combinations ({} values) on {} against the f64 reference",
            self.cases.len(),
            self.checked,
            self.backend
        );
        let _ = writeln!(
            o,
            "tolerance: bound = {:.3e} × Σ|contributions| (see `validate` docs)",
            self.factor
        );
        let _ = writeln!(
            o,
            "{:<20} {:>14} {:>12} {:>14}",
            "quantity", "worst err/bound", "at case", "GPU−mirror ULP"
        );
        for (q, Quantity { name, .. }) in QUANTITIES.iter().enumerate() {
            let (f, c) = self.worst_fraction[q];
            let _ = writeln!(
                o,
                "{name:<20} {f:>14.3e} {:>12} {:>14.1}",
                c, self.worst_ulps[q]
            );
        }
        let mut order: Vec<(f64, usize, usize)> = Vec::new();
        for (ci, c) in self.cases.iter().enumerate() {
            for q in 0..N_QUANTITIES {
                let bound = self.factor * scale(q, &c.scales, c.reference[q]);
                let err = (c.tested[q] - c.reference[q]).abs();
                order.push((
                    if bound > 0.0 {
                        err / bound
                    } else if err > 0.0 {
                        f64::INFINITY
                    } else {
                        0.0
                    },
                    ci,
                    q,
                ));
            }
        }
        order.sort_by(|a, b| b.0.total_cmp(&a.0));
        let _ = writeln!(o, "worst cases:");
        for (f, ci, q) in order.into_iter().take(worst_n) {
            let c = &self.cases[ci];
            let _ = writeln!(
                o,
                "  case {ci:>6} [{}] {}: tested {:.7e}, reference {:.7e}, err/bound {f:.3e}",
                c.label, QUANTITIES[q].name, c.tested[q], c.reference[q]
            );
        }
        let _ = writeln!(
            o,
            "{}",
            if self.passed() {
                "PASS: every value within its bound"
            } else {
                "FAIL"
            }
        );
        o
    }
}

/// Why a sample of 0 combinations is refused.
pub const NO_SAMPLE: &str =
    "--sample 0 is out of range: must be ≥ 1 (leave it out to check every combination)";

/// The combinations to check: all, or `sample` drawn at random (seeded), plus edge cases.
pub fn choose(spec: &Spec, sample: Option<u64>, seed: u64) -> Vec<(String, Params<f64>)> {
    let n = spec.combinations();
    let mut out = Vec::new();
    let indices: Vec<u64> = match sample {
        Some(k) if k < n => (0..k)
            .map(|i| ((unit_hash(seed, i, 7777) * n as f64) as u64).min(n - 1))
            .collect(),
        _ => (0..n).collect(),
    };
    for i in &indices {
        out.push((format!("#{i}"), spec.params(*i)));
    }
    // Edge cases, each applied to a few combinations of the sample.
    let edges: &[(&str, &[(Slot, f64)])] = &[
        (
            "α through 90° (ψ_m = 0)",
            &[(Slot::AlphaMid, 90.0), (Slot::RotationAmplitude, 0.0)],
        ),
        (
            "near-90° mid-stroke α",
            &[(Slot::AlphaMid, 89.0), (Slot::RotationAmplitude, 1.0)],
        ),
        (
            "no stroke: permanent reversal",
            &[(Slot::StrokeAmplitude, 0.0), (Slot::VoltagePP, 0.0)],
        ),
        (
            "ω̂ → 0",
            &[
                (Slot::AngularVelocity, 0.0),
                (Slot::RotationShapeCEta, 0.0),
                (Slot::RotationAmplitude, 0.0),
            ],
        ),
        ("x̂0 before the leading edge", &[(Slot::Axis, -0.5)]),
        ("x̂0 beyond the trailing edge", &[(Slot::Axis, 1.5)]),
        ("fast flip", &[(Slot::RotationDuration, 0.01)]),
        (
            "near-square-wave rotation (C_η = 50)",
            &[(Slot::RotationShapeCEta, 50.0)],
        ),
        (
            "body motion",
            &[
                (Slot::BodyYawRate, 1500.0),
                (Slot::BodyRollRate, -900.0),
                (Slot::BodyVelocityX, 0.05),
            ],
        ),
    ];
    if indices.is_empty() {
        return out;
    }
    let picks = indices.len().clamp(1, 3);
    for (label, changes) in edges {
        for j in 0..picks {
            let base = indices[(j * indices.len().max(1)) / picks];
            let mut p = spec.params(base);
            let mut ok = true;
            for (slot, v) in changes.iter() {
                // Scale motions to the spec's own size (body velocity relative to the tip speed).
                let v = if *slot == Slot::BodyVelocityX {
                    v * p[Slot::WingLength] * p[Slot::Frequency].max(0.1) * 4.0
                } else {
                    *v
                };
                if check(*slot, v).is_err() {
                    ok = false;
                }
                p[*slot] = v;
            }
            if ok && crate::core::kinematics::validate(&p).is_ok() {
                out.push((format!("{label}, #{base}"), p));
            }
        }
    }
    out
}

/// Rounds every slot to f32 (the inputs the f32 paths see).
fn rounded(p: &Params<f64>) -> Params<f64> {
    p.cast::<f32>().cast::<f64>()
}

fn quantities<T: crate::core::real::Real>(s: &model::Summary<T>) -> [f64; N_QUANTITIES] {
    s.to_array().map(|v| v.f64())
}

/// Runs the check on `backend` (a GPU, or the CPU f32 path; the reference checks itself) against
/// the reference: the rows the backend writes for the chosen parameter vectors, each rounded to
/// f32 first so that every path sees the same values.
pub fn run(
    spec: &Spec,
    backend: &dyn Backend,
    sample: Option<u64>,
    seed: u64,
) -> Result<Report, Error> {
    if sample == Some(0) {
        return Err(Error::Unsupported(NO_SAMPLE.into()));
    }
    let chosen = choose(spec, sample, seed);
    let elements: Vec<Element> = spec.elements();
    let params: Vec<Params<f64>> = chosen.iter().map(|(_, p)| rounded(p)).collect();
    let f32_params: Vec<Params<f32>> = params.iter().map(|p| p.cast()).collect();
    let fourier32 = spec.fourier.cast::<f32>();
    // The path under test, as it writes rows.
    let layout = spec.layout();
    let mut job = backend.prepare(spec)?;
    let mut tested: Vec<([f64; N_QUANTITIES], bool)> = Vec::with_capacity(params.len());
    for block in params.chunks(1 << 16) {
        let rows = job.params(block)?;
        let rows = rows.as_f64();
        for r in rows.chunks_exact(layout.width()) {
            let mut q = [0.0; N_QUANTITIES];
            q.copy_from_slice(&r[layout.quantities()]);
            tested.push((q, layout.is_valid(r)));
        }
    }
    let backend = match backend.info() {
        BackendInfo::Gpu { adapter } => format!("{} ({})", adapter.name, adapter.backend),
        BackendInfo::Cpu { .. } => "cpu (f32)".into(),
        BackendInfo::Reference { .. } => "reference (f64 against itself)".into(),
    };
    let tol = Tolerance::default();
    let factor = tol.factor(spec.blade_elements * 2, spec.time_samples);
    let mut report = Report {
        backend,
        factor,
        ..Default::default()
    };
    use rayon::prelude::*;
    let refs: Vec<(model::Summary<f64>, Scales, [f64; N_QUANTITIES])> = params
        .par_iter()
        .zip(f32_params.par_iter())
        .map(|(p, p32)| {
            let (s, sc) = model::evaluate(p, &spec.fourier, &elements, spec.time_samples);
            let (m, _) = model::evaluate(p32, &fourier32, &elements, spec.time_samples);
            (s, sc, quantities(&m))
        })
        .collect();
    for (((label, _), p), ((s, sc, mirror), (t, valid))) in
        chosen.iter().zip(&params).zip(refs.into_iter().zip(tested))
    {
        report.record(Case {
            label: label.clone(),
            params: *p,
            reference: quantities(&s),
            scales: sc,
            tested: t,
            mirror,
            valid,
        });
    }
    Ok(report)
}

/// Used by tests: the GPU adapter for the parity tests, or why there is none.
pub fn test_adapter() -> Result<gpu::Gpu, String> {
    gpu::Gpu::open(gpu::Api::Vulkan, None).or_else(|vk| {
        gpu::Gpu::open(gpu::Api::Any, None)
            .map_err(|any| format!("Vulkan: {vk}; other APIs: {any}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic case: reference 1.0 for every value, scale S = 1, tested off by `err`.
    fn case(err: f64, valid: bool) -> Case {
        let scales = Scales {
            force: 1.0,
            torque: 1.0,
            power: 1.0,
            force_peak: 1.0,
            omega_hat: 1.0,
        };
        Case {
            label: "synthetic".into(),
            params: Params::defaults(),
            reference: [1.0; N_QUANTITIES],
            scales,
            tested: [1.0 + err; N_QUANTITIES],
            mirror: [1.0; N_QUANTITIES],
            valid,
        }
    }

    fn report() -> Report {
        Report {
            factor: 1e-4,
            ..Default::default()
        }
    }

    #[test]
    fn within_the_bound_passes() {
        let mut r = report();
        r.record(case(0.5e-4, true));
        r.record(case(-1e-4, true)); // exactly at the bound: still within
        assert!(r.passed(), "{}", r.render(3));
        assert_eq!(r.checked, 2 * N_QUANTITIES as u64);
        assert!((r.worst() - 1.0).abs() < 1e-9, "worst = {}", r.worst());
        // 0.5e-4 off the mirror, in ULPs (2⁻²³) of S = 1.
        assert!((r.worst_ulps[0] - 1e-4 * 8_388_608.0).abs() < 1.0);
    }

    #[test]
    fn beyond_the_bound_fails() {
        let mut r = report();
        r.record(case(0.0, true));
        r.record(case(2e-4, true));
        assert!(!r.passed());
        assert_eq!(
            r.failures, N_QUANTITIES as u64,
            "every value of the second case"
        );
        assert_eq!(r.worst_fraction[3].1, 1, "the worst is the second case");
        assert!(r.render(3).contains("FAIL"));
    }

    #[test]
    fn invalid_or_nan_fails() {
        let mut r = report();
        r.record(case(0.0, false));
        assert_eq!(
            r.failures, N_QUANTITIES as u64,
            "an invalid combination fails even when the values agree"
        );
        let mut r = report();
        let mut c = case(0.0, true);
        c.reference[4] = f64::NAN;
        r.record(c);
        assert_eq!(
            r.failures, 1,
            "a NaN reference does not pass by comparing false"
        );
        assert!(r.worst().is_nan());
    }

    #[test]
    fn zero_scale_needs_exact_agreement() {
        let mut r = report();
        let mut c = case(0.0, true);
        c.scales = Scales::default(); // S = 0 for all but reynolds (its own value)
        c.tested[0] = 1.0 + 1e-12;
        r.record(c);
        assert_eq!(r.failures, 1);
        assert!(r.worst_fraction[0].0.is_infinite());
    }
}
