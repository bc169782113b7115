//! Hostile and random input: property tests (proptest) on the spec parser and on the
//! kinematics and model over random parameters.
//!
//! - Arbitrary text, TOML token soup and random edits of the example specs go into
//!   `Spec::parse`: it must return (Ok or a `SpecError` with a message), never panic, never hang
//!   (a watchdog aborts the run if one case takes longer than 20 s).
//! - Whatever parses is evaluated at a few of its combinations (`kinematics::angles`,
//!   `model::evaluate`): no panic, and the kinematics of a valid spec are finite.
//! - Random parameter vectors, every slot drawn inside its allowed range (one-sided and open
//!   ranges within a few decades of the default), every family: whenever
//!   `kinematics::validate` accepts the vector, the angles and their derivatives (f64 and the f32
//!   mirror) and every stroke average of `model::evaluate` (f64) are finite.

use flapsweep::core::kinematics::{self, Fourier, MAX_FOURIER_TERMS};
use flapsweep::core::model;
use flapsweep::core::params::{Kind, Params, Slot};
use flapsweep::core::wing::Wing;
use flapsweep::spec::{Spec, HOVER_MAP};
use proptest::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Once;
use std::time::{Duration, Instant};

/// A watchdog: aborts the test process (naming the test) if one case runs past 20 s — a hang
/// must fail the test, not stall CI.
fn watchdog() -> &'static AtomicU64 {
    static STARTED: AtomicU64 = AtomicU64::new(0);
    static ONCE: Once = Once::new();
    static T0: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    ONCE.call_once(|| {
        T0.get_or_init(Instant::now);
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(200));
            let s = STARTED.load(Ordering::SeqCst);
            let now = T0.get().unwrap().elapsed().as_millis() as u64;
            if s != 0 && now.saturating_sub(s) > 20_000 {
                eprintln!("fuzz_spec: a case has run for more than 20 s: a hang; aborting");
                std::process::abort();
            }
        });
    });
    let now = T0.get().unwrap().elapsed().as_millis() as u64 + 1;
    STARTED.store(now, Ordering::SeqCst);
    &STARTED
}

/// Marks the start of a case for the watchdog.
fn case_started() {
    watchdog();
}

const SECTIONS: &[&str] = &[
    "wing",
    "fluid",
    "kinematics",
    "body",
    "model",
    "resolution",
    "sampling",
    "wing.axis_line",
    "kinematics.fourier",
    "nonsense",
    "",
    "wing]",
    "[",
];

fn keys() -> Vec<String> {
    let mut k: Vec<String> = Slot::ALL
        .iter()
        .map(|s| s.info().name.to_string())
        .collect();
    for extra in [
        "preset",
        "planform",
        "r1_hat",
        "r2_hat",
        "csv",
        "root_offset_m",
        "axis_line",
        "fourier",
        "time_samples",
        "blade_elements",
        "mode",
        "count",
        "seed",
        "terms",
        "phi_a0",
        "phi_a",
        "psi_b",
        "angle_deg",
        "point_m",
        "from",
        "to",
        "steps",
        "step",
        "spacing",
        "x",
        "\"q\"",
    ] {
        k.push(extra.to_string());
    }
    k
}

/// Scalar TOML values, hostile ones included.
fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        (-1000.0..1000.0f64).prop_map(|x| format!("{x}")),
        any::<i64>().prop_map(|x| x.to_string()),
        (0i64..300).prop_map(|x| x.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("5e-324".to_string()),
        Just("true".to_string()),
        Just("\"robofly\"".to_string()),
        Just("\"berman-wang\"".to_string()),
        Just("\"log\"".to_string()),
        Just("\"random\"".to_string()),
        Just("\"sobol\"".to_string()),
        Just("\"beta\"".to_string()),
        Just("\"fourier\"".to_string()),
        Just("\"A\"".to_string()),
        Just("\"/nonexistent.csv\"".to_string()),
        "\"[a-z0-9 ._-]{0,12}\"",
    ]
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => scalar(),
        1 => prop::collection::vec(scalar(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
        2 => (scalar(), scalar(), prop::option::of(0i64..40), prop::option::of(scalar()), prop::option::of(scalar()))
            .prop_map(|(f, t, n, st, sp)| {
                let mut parts = vec![format!("from = {f}"), format!("to = {t}")];
                if let Some(n) = n { parts.push(format!("steps = {n}")); }
                if let Some(st) = st { parts.push(format!("step = {st}")); }
                if let Some(sp) = sp { parts.push(format!("spacing = {sp}")); }
                format!("{{ {} }}", parts.join(", "))
            }),
    ]
}

/// TOML-shaped text from the spec's own vocabulary, with hostile values.
fn token_soup() -> impl Strategy<Value = String> {
    let line = prop_oneof![
        1 => prop::sample::select(SECTIONS).prop_map(|s| format!("[{s}]")),
        4 => (prop::sample::select(keys()), value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => "[ -~]{0,30}",
    ];
    prop::collection::vec(line, 0..16).prop_map(|l| l.join("\n"))
}

/// Random edits of a valid spec: deletions, insertions, replacements of bytes at char boundaries.
fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    prop::collection::vec(
        (
            any::<prop::sample::Index>(),
            0usize..3,
            "[ -~\n\u{e9}\u{2212}]{0,4}",
        ),
        1..6,
    )
    .prop_map(move |edits| {
        let mut s = base.to_string();
        for (at, kind, text) in edits {
            let mut i = at.index(s.len() + 1);
            while !s.is_char_boundary(i) {
                i -= 1;
            }
            match kind {
                0 => {
                    let mut j = (i + text.len().max(1)).min(s.len());
                    while !s.is_char_boundary(j) {
                        j += 1;
                    }
                    s.replace_range(i..j, "");
                }
                1 => s.insert_str(i, &text),
                _ => {
                    let mut j = (i + text.len()).min(s.len());
                    while !s.is_char_boundary(j) {
                        j += 1;
                    }
                    s.replace_range(i..j, &text);
                }
            }
        }
        s
    })
}

/// How many fuzzed texts parsed (printed with --nocapture).
static PARSED: AtomicU64 = AtomicU64::new(0);

const TRACE: &str = include_str!("../examples/trace-robofly.toml");

/// Parses; whatever parses must evaluate at a few combinations without panicking, with finite
/// kinematics.
fn parse_and_probe(text: &str) -> Result<(), TestCaseError> {
    case_started();
    let spec = match Spec::parse(text, "fuzz.toml", Path::new("/nonexistent-dir")) {
        Ok(s) => s,
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.starts_with("fuzz.toml"),
                "the error does not name the file: {msg}"
            );
            prop_assert!(!e.message.is_empty());
            return Ok(());
        }
    };
    PARSED.fetch_add(1, Ordering::Relaxed);
    let n = spec.combinations();
    prop_assert!(n >= 1);
    let ts = spec.time_samples.min(12);
    let elements = spec
        .wing
        .elements(spec.blade_elements.min(4), spec.axis_line.as_ref());
    for index in [0, n / 2, n - 1] {
        let p = spec.params(index);
        let period = kinematics::period(&p);
        prop_assert!(
            period.is_finite() && period > 0.0,
            "period {period} at {index}"
        );
        for i in 0..ts {
            let t = model::sample_time(period, i, ts);
            let a = kinematics::angles(&p, &spec.fourier, t);
            let all = [
                a.phi, a.theta, a.psi, a.dphi, a.dtheta, a.dpsi, a.ddphi, a.ddtheta, a.ddpsi,
            ];
            prop_assert!(
                all.iter().all(|v| v.is_finite()),
                "non-finite kinematics {all:?} at combination {index}, t = {t}, spec:\n{text}"
            );
        }
        let _ = model::evaluate(&p, &spec.fourier, &elements, ts);
    }
    Ok(())
}

/// A value inside the slot's range: closed ranges uniformly (ends included), one-sided and open
/// ones within three decades of the default (log-uniform for positive slots).
fn draw(slot: Slot, u: f64, v: f64) -> f64 {
    let i = slot.info();
    match i.kind {
        Kind::Choice(names) => ((u * names.len() as f64) as usize).min(names.len() - 1) as f64,
        Kind::Bool => (u < 0.5) as u8 as f64,
        Kind::Real { min, max } if min.is_finite() && max.is_finite() => {
            if v < 0.05 {
                min
            } else if v > 0.95 {
                max
            } else {
                min + (max - min) * u
            }
        }
        Kind::Real { min, .. } if min >= 0.0 => {
            let d = if i.default > 0.0 { i.default } else { 1.0 };
            if min == 0.0 && v < 0.05 {
                0.0
            } else {
                d * 10f64.powf(-3.0 + 6.0 * u)
            }
        }
        Kind::Real { .. } => {
            let d = i.default.abs().max(1.0);
            d * 1000.0 * (2.0 * u - 1.0)
        }
    }
}

fn params_strategy() -> impl Strategy<Value = (Params<f64>, Fourier<f64>)> {
    let n = Slot::ALL.len();
    (
        prop::collection::vec((0.0..1.0f64, 0.0..1.0f64), n),
        1usize..=MAX_FOURIER_TERMS,
        prop::collection::vec(-1.5..1.5f64, 3 * (1 + 2 * MAX_FOURIER_TERMS)),
    )
        .prop_map(|(uv, terms, coeffs)| {
            let mut p = Params::<f64>::defaults();
            for (s, (u, v)) in Slot::ALL.iter().zip(uv) {
                p[*s] = draw(*s, u, v);
            }
            let mut f = Fourier::zero();
            f.terms = terms;
            let mut c = coeffs.into_iter();
            for series in [&mut f.phi, &mut f.theta, &mut f.psi] {
                series.a0 = c.next().unwrap();
                for k in 0..MAX_FOURIER_TERMS {
                    series.a[k] = c.next().unwrap() / (k + 1) as f64;
                    series.b[k] = c.next().unwrap() / (k + 1) as f64;
                }
            }
            (p, f)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>()) {
        parse_and_probe(&text)?;
    }

    #[test]
    fn toml_token_soup_never_panics(text in token_soup()) {
        parse_and_probe(&text)?;
    }

    #[test]
    fn edited_hover_map_never_panics(text in mutated(HOVER_MAP)) {
        parse_and_probe(&text)?;
    }

    #[test]
    fn edited_trace_spec_never_panics(text in mutated(TRACE)) {
        parse_and_probe(&text)?;
    }

    #[test]
    fn valid_parameters_give_finite_kinematics_and_forces((p, f) in params_strategy(), t in 0.0..1.0f64) {
        case_started();
        // A rejected vector is redrawn; too many rejections fail the test (coverage guard).
        prop_assume!(kinematics::validate(&p).is_ok());
        let period = kinematics::period(&p);
        prop_assert!(period.is_finite() && period > 0.0);
        let t = t * period;
        let a = kinematics::angles(&p, &f, t);
        let all = [a.phi, a.theta, a.psi, a.dphi, a.dtheta, a.dpsi, a.ddphi, a.ddtheta, a.ddpsi];
        prop_assert!(all.iter().all(|v| v.is_finite()), "f64 kinematics {all:?} for {p:?}");
        let a32 = kinematics::angles(&p.cast::<f32>(), &f.cast::<f32>(), t as f32);
        let all32 = [a32.phi, a32.theta, a32.psi, a32.dphi, a32.dtheta, a32.dpsi, a32.ddphi, a32.ddtheta, a32.ddpsi];
        prop_assert!(all32.iter().all(|v| v.is_finite()), "f32 kinematics {all32:?} for {p:?}");
        let elements = Wing::preset("robofly").unwrap().elements(4, None);
        let (s, _) = model::evaluate(&p, &f, &elements, 8);
        let q = s.to_array();
        let names: Vec<&str> = model::QUANTITIES.iter().map(|q| q.name).collect();
        let bad: Vec<(&str, f64)> = names.iter().copied().zip(q).filter(|(_, v)| !v.is_finite()).collect();
        prop_assert!(bad.is_empty(), "non-finite stroke averages {bad:?} for family {} and {p:?}", p.choice(Slot::Family));
    }
}

/// Random edits of a valid spec must often still parse, or the probes above test nothing.
#[test]
fn most_light_edits_still_parse() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strategy = mutated(TRACE);
    let (mut ok, total) = (0, 300);
    for _ in 0..total {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        if Spec::parse(&text, "fuzz.toml", Path::new(".")).is_ok() {
            ok += 1;
        }
    }
    println!("{ok} of {total} edited trace specs parse");
    assert!(
        ok >= total / 10,
        "only {ok} of {total} edited specs parse: the fuzzing reaches no evaluation"
    );
}

/// Inputs at the parse-time limits: deep nesting (arrays, inline tables), a step that gives more
/// values than a u64 counts, ranges whose span overflows, subnormal values. Each is an error (a
/// message at its place), never a stack overflow, a wrapped count or a non-finite axis value.
#[test]
fn inputs_at_the_limits_are_refused() {
    let refused = |text: &str, says: &str| {
        case_started();
        match Spec::parse(text, "limits.toml", Path::new(".")) {
            Ok(s) => panic!("{text:.80} parsed, axes {:?}", s.axes),
            Err(e) => assert!(e.to_string().contains(says), "{text:.80}: {e}"),
        }
    };
    let deep = |open: &str, close: &str| {
        format!(
            "[kinematics]\nfrequency_hz = {}1{}\n",
            open.repeat(100_000),
            close.repeat(100_000)
        )
    };
    refused(&deep("[", "]"), "malformed TOML");
    refused(&deep("{ a = ", " }"), "malformed TOML");
    for step in ["1e-20", "1e-300", "5e-324"] {
        refused(
            &format!(
                "[kinematics]\nstroke_amplitude_deg = {{ from = 10, to = 20, step = {step} }}\n"
            ),
            "more than one axis may have",
        );
    }
    refused(
        "[kinematics]\ndeviation_phase_deg = { from = -1e308, to = 1e308, steps = 2 }\n",
        "spans more than the largest number",
    );
    refused(
        "[kinematics]\ndeviation_phase_deg = { from = 1e308, to = -1e308, step = -1e308 }\n",
        "spans more than the largest number",
    );
    refused(
        "[fluid]\ndensity_kg_m3 = 1e-310\n",
        "at least 2.2250738585072014e-308",
    );
    // Just inside: the largest finite span, and a step that gives exactly the most values.
    let s = Spec::parse(
        "[kinematics]\ndeviation_phase_deg = { from = -8e307, to = 8e307, steps = 3 }\n",
        "limits.toml",
        Path::new("."),
    )
    .unwrap();
    assert!(s.axes[0].values.iter().all(|v| v.is_finite()));
}
