//! Hostile input for every parser but the spec's (which `tests/fuzz_spec.rs` covers): property
//! tests (proptest) that feed random bytes and random edits of a valid file to
//!
//! - the wing CSV (`Wing::read_csv`), then its blade elements and morphology;
//! - the Fourier angle CSV (`Fourier::fit_csv`), then the kinematics it fits;
//! - the forces CSV (`fit::parse_forces`), then a window of it;
//! - the reduction expressions (`reduce::expr::Expr::compile`), then one evaluation;
//! - the NPY header and rows (`io::read_npy`);
//! - the sidecar JSON (`io::Sidecar::parse`).
//!
//! Each must return (Ok or an error with a message), never panic, overflow its stack or hang:
//! a watchdog aborts the run if one case takes longer than 20 s. The case counts keep the whole
//! file to seconds, so CI runs it with the other tests (`cargo test --test fuzz_parsers`);
//! `PROPTEST_CASES=100000` runs a longer campaign.

use flapsweep::backend::BackendInfo;
use flapsweep::core::kinematics::{self, Fourier};
use flapsweep::core::params::Params;
use flapsweep::core::wing::Wing;
use flapsweep::fit;
use flapsweep::io::{npy_header, read_npy, Dtype, Sidecar};
use flapsweep::reduce::expr::{Expr, Type};
use flapsweep::spec::Spec;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Once, OnceLock};
use std::time::{Duration, Instant};

/// Marks the start of a case for a watchdog that aborts the process (a hang must fail the run,
/// not stall CI) if any case runs past 20 s.
fn case_started() {
    static STARTED: AtomicU64 = AtomicU64::new(0);
    static ONCE: Once = Once::new();
    static T0: OnceLock<Instant> = OnceLock::new();
    ONCE.call_once(|| {
        T0.get_or_init(Instant::now);
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(200));
            let s = STARTED.load(Ordering::SeqCst);
            let now = T0.get().unwrap().elapsed().as_millis() as u64;
            if s != 0 && now.saturating_sub(s) > 20_000 {
                eprintln!("fuzz_parsers: a case has run for more than 20 s: a hang; aborting");
                std::process::abort();
            }
        });
    });
    STARTED.store(
        T0.get().unwrap().elapsed().as_millis() as u64 + 1,
        Ordering::SeqCst,
    );
}

/// A scratch folder for the parsers that read a path, one per test thread.
fn scratch(name: &str) -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("flapsweep-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    });
    let t =
        format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_alphanumeric(), "");
    dir.join(format!("{t}-{name}"))
}

/// Pieces an edit may insert: the tokens the formats are made of, and hostile numbers.
const TOKENS: &[&str] = &[
    ",",
    "\n",
    "\r\n",
    "#",
    "\"",
    "'",
    ":",
    "{",
    "}",
    "[",
    "]",
    "(",
    ")",
    "-",
    "+",
    "e",
    "E",
    ".",
    "0",
    "1",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e999",
    "0.5",
    "18446744073709551616",
    "99999999999999999999",
    "\u{0}",
    "\u{feff}",
    "α",
    "é",
    "\u{202e}",
    " ",
    "\t",
    "r_mm",
    "chord_mm",
    "x_le_mm",
    "t",
    "phi_deg",
    "psi_deg",
    "theta_deg",
    "t_s",
    "fx_N",
    "fy_N",
    "fz_N",
    "lift_mean",
    "abs(",
    "min(",
    "&&",
    "||",
    "!",
    "<=",
    "==",
    "/",
    "'descr'",
    "'<f4'",
    "'<f8'",
    "'shape'",
    "'fortran_order'",
    "False",
    "True",
    "\"format\"",
    "\"rows\"",
    "\"axes\"",
    "\"values\"",
    "null",
    "true",
    "[[[[[[[[",
    "]]]]]]]]",
    "((((((((",
];

/// One edit of a file: at a fraction of its length, delete some bytes, insert a token, insert
/// random bytes, or repeat a stretch.
#[derive(Clone, Debug)]
enum Edit {
    Delete(f64, usize),
    Token(f64, usize),
    Bytes(f64, Vec<u8>),
    Repeat(f64, usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0f64, 1..16usize).prop_map(|(at, n)| Edit::Delete(at, n)),
        (0.0..1.0f64, 0..TOKENS.len()).prop_map(|(at, t)| Edit::Token(at, t)),
        (0.0..1.0f64, proptest::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, b)| Edit::Bytes(at, b)),
        (0.0..1.0f64, 1..64usize, 1..200usize).prop_map(|(at, n, k)| Edit::Repeat(at, n, k)),
    ]
}

/// `base` with `edits` applied in turn.
fn apply(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = base.to_vec();
    for e in edits {
        let at = |f: f64, v: &Vec<u8>| ((f * v.len() as f64) as usize).min(v.len());
        match e {
            Edit::Delete(f, n) => {
                let i = at(*f, &v);
                let j = (i + n).min(v.len());
                v.drain(i..j);
            }
            Edit::Token(f, t) => {
                let i = at(*f, &v);
                v.splice(i..i, TOKENS[*t].bytes());
            }
            Edit::Bytes(f, b) => {
                let i = at(*f, &v);
                v.splice(i..i, b.iter().copied());
            }
            Edit::Repeat(f, n, k) => {
                let i = at(*f, &v);
                let j = (i + n).min(v.len());
                let piece = v[i..j].to_vec();
                for _ in 0..*k {
                    v.splice(j..j, piece.iter().copied());
                }
            }
        }
    }
    v
}

/// Random bytes, random tokens, or edits of `base`.
fn input(base: &'static [u8]) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        1 => proptest::collection::vec(any::<u8>(), 0..256),
        1 => proptest::collection::vec(0..TOKENS.len(), 0..64)
            .prop_map(|t| t.iter().flat_map(|&i| TOKENS[i].bytes()).collect()),
        3 => proptest::collection::vec(edit(), 1..6).prop_map(move |e| apply(base, &e)),
    ]
}

const WING_CSV: &[u8] =
    b"# a measured wing\nr_mm,chord_mm,x_le_mm\n0,0.5,0.2\n3,2,0.5\n8,4,1.2\n11,0,0.1\n";
const FOURIER_CSV: &[u8] = b"t,phi_deg,theta_deg,psi_deg\n0,60,0,45\n0.1,48,3,30\n0.2,18,5,0\n0.3,-18,3,-30\n0.4,-48,0,-45\n0.5,-60,-3,-45\n0.6,-48,-5,-30\n0.7,-18,-3,0\n0.8,18,0,30\n0.9,48,3,45\n";
const FORCES_CSV: &[u8] = b"t_s,fx_N,fy_N,fz_N\n0,0.1,0,0.2\n0.5,0.2,0.01,0.3\n1.0,-0.1,0,0.25\n1.5,0.05,-0.01,0.1\n2.0,0.1,0,0.2\n";
const EXPRESSION: &[u8] = b"lift_mean > 1e-5 && (power_mean / lift_mean < 3 || !(abs(thrust_mean) >= min(1, sqrt(valid))))";

fn names() -> Vec<String> {
    ["lift_mean", "thrust_mean", "power_mean", "valid"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

fn npy_file() -> &'static [u8] {
    static F: OnceLock<Vec<u8>> = OnceLock::new();
    F.get_or_init(|| {
        let mut v = npy_header(Dtype::F32, 3, 2);
        for x in [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        v
    })
}

fn sidecar_file() -> &'static [u8] {
    static F: OnceLock<Vec<u8>> = OnceLock::new();
    F.get_or_init(|| {
        let spec = Spec::hover_map();
        let s = Sidecar::new(
            &spec,
            BackendInfo::Reference {
                precision: "f64".into(),
            },
            Dtype::F64,
            None,
            None,
        );
        serde_json::to_vec_pretty(&s.to_json()).unwrap()
    })
}

/// Writes `bytes` to a scratch file named `name` and returns its path.
fn file(name: &str, bytes: &[u8]) -> PathBuf {
    let p = scratch(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn wing(bytes: &[u8]) {
    case_started();
    let p = file("w.csv", bytes);
    if let Ok((w, le)) = Wing::read_csv(&p) {
        let _ = w.morphology();
        let e = match &le {
            Some(le) => w.elements_with_leading_edge(8, le),
            None => w.elements(8, None),
        };
        assert_eq!(e.len(), 8);
    }
}

fn fourier(bytes: &[u8], terms: usize) {
    case_started();
    let p = file("f.csv", bytes);
    if let Ok((f, _report)) = Fourier::fit_csv(&p, terms) {
        let mut params = Params::<f64>::defaults();
        params[flapsweep::core::params::Slot::Family] =
            flapsweep::core::params::Family::Fourier as usize as f64;
        let _ = kinematics::angles(&params, &f, 0.3);
    }
}

fn forces(bytes: &[u8]) {
    case_started();
    let text = String::from_utf8_lossy(bytes);
    if let Ok(s) = fit::parse_forces(&text, "forces.csv") {
        let (t0, t1) = (s.t[0], *s.t.last().unwrap());
        let _ = s.window(t0, t1);
        let _ = s.window(f64::NAN, t1);
    }
}

fn expression(bytes: &[u8]) {
    case_started();
    let text = String::from_utf8_lossy(bytes);
    for want in [Type::Bool, Type::Number] {
        match Expr::compile(&text, &names(), want) {
            Ok(e) => {
                let _ = e.eval(&[1.0, f64::NAN, -0.0, 1.0]);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

fn npy(bytes: &[u8]) {
    case_started();
    let p = file("m.npy", bytes);
    if let Ok((rows, cols, data)) = read_npy(&p) {
        assert_eq!(rows * cols, data.len());
    }
}

fn sidecar(bytes: &[u8]) {
    case_started();
    let text = String::from_utf8_lossy(bytes);
    if let Ok(s) = Sidecar::parse(&text, Path::new("m.json")) {
        let _ = s.to_json();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn wing_csv_never_panics(b in input(WING_CSV)) { wing(&b) }

    #[test]
    fn fourier_csv_never_panics(b in input(FOURIER_CSV), terms in 1..=kinematics::MAX_FOURIER_TERMS) { fourier(&b, terms) }

    #[test]
    fn forces_csv_never_panics(b in input(FORCES_CSV)) { forces(&b) }

    #[test]
    fn expressions_never_panic(b in input(EXPRESSION)) { expression(&b) }

    #[test]
    fn npy_bytes_never_panic(b in proptest::collection::vec(any::<u8>(), 0..256), magic in any::<bool>()) {
        let mut v = if magic { b"\x93NUMPY".to_vec() } else { Vec::new() };
        v.extend(b);
        npy(&v)
    }

    #[test]
    fn npy_edits_never_panic(e in proptest::collection::vec(edit(), 1..6)) { npy(&apply(npy_file(), &e)) }

    #[test]
    fn sidecar_never_panics(e in proptest::collection::vec(edit(), 1..6)) { sidecar(&apply(sidecar_file(), &e)) }

    #[test]
    fn sidecar_bytes_never_panic(b in proptest::collection::vec(any::<u8>(), 0..256)) { sidecar(&b) }
}

/// The seeds of the campaign parse: the edits start from valid files, so a mutation that is
/// caught is one the parser saw whole.
#[test]
fn the_seeds_are_valid() {
    wing(WING_CSV);
    assert!(Wing::read_csv(&file("seed-w.csv", WING_CSV)).is_ok());
    assert!(Fourier::fit_csv(&file("seed-f.csv", FOURIER_CSV), 4).is_ok());
    assert!(fit::parse_forces(std::str::from_utf8(FORCES_CSV).unwrap(), "f.csv").is_ok());
    let text = std::str::from_utf8(EXPRESSION).unwrap();
    assert!(Expr::compile(text, &names(), Type::Bool).is_ok());
    assert_eq!(read_npy(&file("seed.npy", npy_file())).unwrap().0, 3);
    assert!(Sidecar::parse(
        std::str::from_utf8(sidecar_file()).unwrap(),
        Path::new("m.json")
    )
    .is_ok());
}

/// Hostile inputs found by hand, each kept as a case: deep nesting and huge repeats.
#[test]
fn deep_and_huge_inputs_are_refused_without_overflow() {
    let deep = format!("{}lift_mean{}", "(".repeat(100_000), ")".repeat(100_000));
    assert!(Expr::compile(&deep, &names(), Type::Number).is_err());
    let json = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(Sidecar::parse(&json, Path::new("m.json")).is_err());
    let mut forces = b"t_s,fx_N,fy_N,fz_N\n".to_vec();
    for i in 0..3 {
        forces.extend_from_slice(format!("{i},1e308,1e308,1e308\n").as_bytes());
    }
    self::forces(&forces);
}
