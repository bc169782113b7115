//! The in-stream reductions (`flapsweep::reduce`) against brute force on the full map of the
//! same spec: `--keep`, `--top` (with ties), `--pareto` (2 and 3 objectives, ties and NaN
//! objectives), `--summary` (with its grid marginals), over any chunking (one-row chunks
//! included) and over shard merges of disjoint index ranges. Invalid rows are injected into the
//! map (valid = 0, every output NaN) and must never be kept, ranked or on a front.

mod common;

use flapsweep::backend::cpu_rows;
use flapsweep::core::model::QUANTITIES;
use flapsweep::reduce::{write_merged, Reducer, Request, State};
use flapsweep::spec::Spec;

/// 3 × 4 × 3 × 2 = 72 combinations; alpha_mid_deg and the amplitude repeat across many rows, so
/// objectives over them tie.
const SPEC: &str = r#"[wing]
preset = "robofly"

[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4

[kinematics]
family = "berman-wang"
frequency_hz = 0.168
stroke_amplitude_deg = { from = 60, to = 180, steps = 3 }
alpha_mid_deg = [10, 30, 55, 80]
rotation_phase = [-0.1, 0.0, 0.1]

[model]
translational = "dickinson1999"
rotational = "theory"
axis = [0.0, 0.5]
added_mass = true

[resolution]
time_samples = 16
blade_elements = 4
"#;

const KEEP: &str = "lift_mean > 0.02 && power_mean / lift_mean < 0.3 || alpha_mid_deg == 30";

struct Map {
    spec: Spec,
    width: usize,
    rows: Vec<f64>,
}

impl Map {
    fn new() -> Map {
        let spec = common::spec(SPEC);
        let n = spec.combinations();
        let mut rows = cpu_rows::<f64>(&spec, &spec.elements(), 0, n);
        let width = flapsweep::backend::row_width(spec.axes.len());
        // Every 7th row invalid, its outputs NaN.
        for (i, r) in rows.chunks_exact_mut(width).enumerate() {
            if i % 7 == 3 {
                for v in &mut r[spec.axes.len()..width - 1] {
                    *v = f64::NAN;
                }
                r[width - 1] = 0.0;
            }
        }
        Map { spec, width, rows }
    }
    fn n(&self) -> usize {
        self.rows.len() / self.width
    }
    fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.width..(i + 1) * self.width]
    }
    fn valid(&self, i: usize) -> bool {
        self.row(i)[self.width - 1] == 1.0
    }
    fn col(&self, name: &str) -> usize {
        let names = flapsweep::reduce::Columns::of(&self.spec).names;
        names.iter().position(|n| n == name).unwrap() - 1
    }
    fn get(&self, i: usize, name: &str) -> f64 {
        self.row(i)[self.col(name)]
    }
    /// Feeds rows `from..to` in chunks of `chunk`.
    fn feed(&self, r: &mut Reducer, from: usize, to: usize, chunk: usize) {
        let mut s = from;
        while s < to {
            let e = (s + chunk).min(to);
            r.feed(s as u64, &self.rows[s * self.width..e * self.width]);
            s = e;
        }
    }
}

fn requests() -> Vec<Request> {
    vec![
        Request {
            keep: Some(KEEP.into()),
            top: Some(5),
            by: Some("lift_mean / power_mean".into()),
            pareto: Some("max:lift_mean,min:power_mean".into()),
            summary: true,
            ..Default::default()
        },
        Request {
            top: Some(10),
            by: Some("alpha_mid_deg".into()),
            min: true,
            pareto: Some("max:stroke_amplitude_deg,min:alpha_mid_deg,max:sqrt(lift_mean)".into()),
            ..Default::default()
        },
    ]
}

/// Brute force: the indices of the best `k` valid rows with a finite key, by key then index.
fn brute_top(m: &Map, k: usize, min: bool, key: impl Fn(usize) -> f64) -> Vec<u64> {
    let mut v: Vec<(f64, usize)> = (0..m.n())
        .filter(|&i| m.valid(i) && key(i).is_finite())
        .map(|i| (if min { key(i) } else { -key(i) }, i))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    v.iter().take(k).map(|x| x.1 as u64).collect()
}

/// Brute force: every valid row with finite objectives that no other dominates (of equal
/// objective vectors only the lowest index), by index. Objectives as minimised.
fn brute_front(m: &Map, obj: impl Fn(usize) -> Vec<f64>) -> Vec<u64> {
    let pts: Vec<(usize, Vec<f64>)> = (0..m.n())
        .filter(|&i| m.valid(i))
        .map(|i| (i, obj(i)))
        .filter(|(_, o)| o.iter().all(|v| v.is_finite()))
        .collect();
    let dom = |p: &(usize, Vec<f64>), q: &(usize, Vec<f64>)| {
        p.1.iter().zip(&q.1).all(|(a, b)| a <= b)
            && (p.1.iter().zip(&q.1).any(|(a, b)| a < b) || p.0 < q.0)
    };
    pts.iter()
        .filter(|q| !pts.iter().any(|p| dom(p, q)))
        .map(|q| q.0 as u64)
        .collect()
}

fn top_indices(r: &Reducer) -> Vec<u64> {
    r.top
        .as_ref()
        .unwrap()
        .sorted()
        .iter()
        .map(|t| t.index)
        .collect()
}
fn front_indices(r: &Reducer) -> Vec<u64> {
    r.front_points().iter().map(|p| p.index).collect()
}

/// The brute-force answers of request `which`, checked against a reducer fed the whole map.
fn check(m: &Map, which: usize, r: &Reducer, kept: &[f64], what: &str) {
    let l = |i| m.get(i, "lift_mean");
    let p = |i| m.get(i, "power_mean");
    let a = |i| m.get(i, "alpha_mid_deg");
    let amp = |i| m.get(i, "stroke_amplitude_deg");
    assert_eq!(r.rows, m.n() as u64, "{what}");
    assert_eq!(
        r.invalid,
        (0..m.n()).filter(|&i| !m.valid(i)).count() as u64,
        "{what}"
    );
    if which == 0 {
        let want: Vec<u64> = (0..m.n())
            .filter(|&i| m.valid(i) && ((l(i) > 0.02 && p(i) / l(i) < 0.3) || a(i) == 30.0))
            .map(|i| i as u64)
            .collect();
        let w = m.width + 1;
        let got: Vec<u64> = kept.chunks_exact(w).map(|r| r[0] as u64).collect();
        assert_eq!(got, want, "{what}: --keep");
        assert!(
            !want.is_empty() && want.len() < m.n(),
            "the filter selects some rows"
        );
        // A kept row is its index then the whole row.
        for k in kept.chunks_exact(w) {
            assert_eq!(&k[1..], m.row(k[0] as usize), "{what}: kept row");
        }
        // --keep restricts --top and --pareto to the kept rows: outside them, NaN.
        let kept_only = |i: usize, v: f64| {
            if want.contains(&(i as u64)) {
                v
            } else {
                f64::NAN
            }
        };
        let top = brute_top(m, 5, false, |i| kept_only(i, l(i) / p(i)));
        assert_eq!(top_indices(r), top, "{what}: --top");
        let front = brute_front(m, |i| vec![kept_only(i, -l(i)), p(i)]);
        assert_ne!(
            front,
            brute_front(m, |i| vec![-l(i), p(i)]),
            "the filter matters"
        );
        assert!(front.len() >= 2, "a front of several points: {front:?}");
        assert_eq!(front_indices(r), front, "{what}: --pareto");
        // The front's rows are the map's rows.
        for pt in r.front_points() {
            assert_eq!(pt.row, m.row(pt.index as usize), "{what}: front row");
        }
        summary(m, r, what);
    } else {
        let top = brute_top(m, 10, true, a);
        // Ties: the 10 smallest alpha_mid_deg are all 10°, so the lowest indices win.
        assert!(top.iter().all(|&i| a(i as usize) == 10.0));
        assert_eq!(top_indices(r), top, "{what}: --top --min with ties");
        let front = brute_front(m, |i| vec![-amp(i), a(i), -l(i).sqrt()]);
        assert!(
            (0..m.n()).any(|i| m.valid(i) && l(i) < 0.0),
            "some rows have a NaN objective"
        );
        assert_eq!(
            front_indices(r),
            front,
            "{what}: 3-objective --pareto with ties and NaN"
        );
    }
}

/// The summary against two-pass statistics of the valid rows.
fn summary(m: &Map, r: &Reducer, what: &str) {
    let js = r.summary_json(&m.spec).unwrap();
    let valid: Vec<usize> = (0..m.n()).filter(|&i| m.valid(i)).collect();
    for q in QUANTITIES {
        let xs: Vec<(usize, f64)> = valid.iter().map(|&i| (i, m.get(i, q.name))).collect();
        let o = &js["outputs"][q.name];
        let mean = xs.iter().map(|x| x.1).sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x.1 - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        let min = xs.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
        let max = xs.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
        let imin = xs.iter().find(|x| x.1 == min).unwrap().0 as u64;
        let imax = xs.iter().find(|x| x.1 == max).unwrap().0 as u64;
        assert_eq!(o["count"], xs.len() as u64, "{what}: {}", q.name);
        assert_eq!(o["min"].as_f64().unwrap(), min, "{what}: {}", q.name);
        assert_eq!(o["max"].as_f64().unwrap(), max, "{what}: {}", q.name);
        assert_eq!(o["index_of_min"], imin, "{what}: {}", q.name);
        assert_eq!(o["index_of_max"], imax, "{what}: {}", q.name);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300) + 1e-300;
        assert!(
            close(o["mean"].as_f64().unwrap(), mean),
            "{what}: {} mean",
            q.name
        );
        let sd = o["std"].as_f64().unwrap();
        assert!(
            (sd - var.sqrt()).abs() <= 1e-9 * var.sqrt() + 1e-300,
            "{what}: {} std",
            q.name
        );
        // Marginals: per value of each axis, over the valid rows with that value.
        for a in &m.spec.axes {
            let mg = &js["marginals"][a.name()][q.name];
            for (j, v) in a.values.iter().enumerate() {
                let sel: Vec<f64> = valid
                    .iter()
                    .filter(|&&i| m.get(i, a.name()) == *v)
                    .map(|&i| m.get(i, q.name))
                    .collect();
                let mean = sel.iter().sum::<f64>() / sel.len() as f64;
                let max = sel.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    close(mg["mean"][j].as_f64().unwrap(), mean),
                    "{what}: {} at {}={v}",
                    q.name,
                    a.name()
                );
                assert_eq!(
                    mg["max"][j].as_f64().unwrap(),
                    max,
                    "{what}: {} at {}={v}",
                    q.name,
                    a.name()
                );
            }
        }
    }
}

#[test]
fn every_reduction_matches_brute_force_over_any_chunking() {
    let m = Map::new();
    for (which, req) in requests().iter().enumerate() {
        for chunk in [1, 5, 17, m.n()] {
            let mut r = Reducer::new(&m.spec, req).unwrap();
            let mut kept = Vec::new();
            let mut s = 0;
            while s < m.n() {
                let e = (s + chunk).min(m.n());
                m.feed(&mut r, s, e, chunk);
                kept.extend(r.take_kept());
                s = e;
            }
            check(
                &m,
                which,
                &r,
                &kept,
                &format!("request {which}, chunks of {chunk}"),
            );
        }
    }
}

#[test]
fn shard_merges_equal_the_whole() {
    let m = Map::new();
    for (which, req) in requests().iter().enumerate() {
        // Two shards split anywhere, and three shards taking chunks in turn, merged either way.
        for split in [0, 1, 36, 71, 72] {
            let mut a = Reducer::new(&m.spec, req).unwrap();
            let mut b = Reducer::new(&m.spec, req).unwrap();
            m.feed(&mut a, 0, split, 4);
            m.feed(&mut b, split, m.n(), 3);
            let mut kept = a.take_kept();
            kept.extend(b.take_kept());
            a.merge(b);
            check(
                &m,
                which,
                &a,
                &kept,
                &format!("request {which}, shards split at {split}"),
            );
        }
        let mut parts: Vec<Reducer> = (0..3)
            .map(|_| Reducer::new(&m.spec, req).unwrap())
            .collect();
        for (c, s) in (0..m.n()).step_by(5).enumerate() {
            m.feed(&mut parts[c % 3], s, (s + 5).min(m.n()), 5);
        }
        let mut kept: Vec<Vec<f64>> = parts.iter_mut().map(|p| p.take_kept()).collect();
        let mut whole = parts.pop().unwrap();
        while let Some(p) = parts.pop() {
            whole.merge(p);
        }
        // Kept rows are streamed per shard: in index order after sorting by index.
        let w = m.width + 1;
        let mut rows: Vec<Vec<f64>> = kept
            .iter_mut()
            .flat_map(|k| k.chunks_exact(w).map(<[f64]>::to_vec).collect::<Vec<_>>())
            .collect();
        rows.sort_by(|x, y| x[0].total_cmp(&y[0]));
        check(
            &m,
            which,
            &whole,
            &rows.concat(),
            &format!("request {which}, 3 interleaved shards"),
        );
    }
}

#[test]
fn bad_requests_are_refused_before_any_row() {
    let m = Map::new();
    let bad = |r: Request| Reducer::new(&m.spec, &r).unwrap_err().to_string();
    let e = bad(Request {
        keep: Some("lift > 1".into()),
        ..Default::default()
    });
    assert!(
        e.contains("--keep")
            && e.contains("unknown name `lift`")
            && e.contains("lift_mean, thrust_mean"),
        "{e}"
    );
    let e = bad(Request {
        top: Some(3),
        ..Default::default()
    });
    assert!(e.contains("--top needs --by"), "{e}");
    let e = bad(Request {
        by: Some("lift_mean".into()),
        ..Default::default()
    });
    assert!(e.contains("give --top"), "{e}");
    let e = bad(Request {
        top: Some(3),
        by: Some("lift_mean > 0".into()),
        ..Default::default()
    });
    assert!(
        e.contains("--by") && e.contains("a number is needed"),
        "{e}"
    );
    let e = bad(Request {
        pareto: Some("max:lift_mean".into()),
        ..Default::default()
    });
    assert!(e.contains("1 objective given, 2–4 allowed"), "{e}");
    let e = bad(Request {
        pareto: Some("max:lift_mean,least:power_mean".into()),
        ..Default::default()
    });
    assert!(e.contains("must start with `max:` or `min:`"), "{e}");
    let e = bad(Request {
        pareto: Some("max:a,min:b,min:c,min:d,min:e".into()),
        ..Default::default()
    });
    assert!(e.contains("5 objectives given"), "{e}");
    // Commas inside a function call do not split objectives.
    let ok = Request {
        pareto: Some("max:min(lift_mean, 1),min:power_mean".into()),
        ..Default::default()
    };
    assert_eq!(
        Reducer::new(&m.spec, &ok)
            .unwrap()
            .pareto
            .unwrap()
            .objectives
            .len(),
        2
    );
}

/// `feed_f32` converts a big chunk a slice at a time: the same answers (indices included) as
/// feeding the same values in f64 one row at a time.
#[test]
fn f32_chunks_larger_than_a_slice_reduce_the_same() {
    let m = Map::new();
    let n = 10_000;
    let w = m.width;
    let mut rows32 = Vec::with_capacity(n * w);
    for i in 0..n {
        let r = m.row(i % m.n());
        rows32.extend(
            r.iter()
                .map(|v| (*v * (1.0 + (i % 13) as f64 * 1e-3)) as f32),
        );
        let last = rows32.len() - 1;
        rows32[last] = r[w - 1] as f32;
    }
    let rows64: Vec<f64> = rows32.iter().map(|v| *v as f64).collect();
    let req = &requests()[0];
    let mut a = Reducer::new(&m.spec, req).unwrap();
    a.feed_f32(0, &rows32);
    let mut b = Reducer::new(&m.spec, req).unwrap();
    for i in 0..n {
        b.feed(i as u64, &rows64[i * w..(i + 1) * w]);
    }
    assert_eq!(top_indices(&a), top_indices(&b));
    assert_eq!(front_indices(&a), front_indices(&b));
    assert!(
        top_indices(&a).iter().any(|&i| i >= 4096),
        "{:?}",
        top_indices(&a)
    );
    assert_eq!(a.take_kept(), b.take_kept());
    let (sa, sb) = (
        a.summary_json(&m.spec).unwrap(),
        b.summary_json(&m.spec).unwrap(),
    );
    for q in QUANTITIES {
        for k in ["min", "max", "index_of_min", "index_of_max", "count"] {
            assert_eq!(
                sa["outputs"][q.name][k], sb["outputs"][q.name][k],
                "{} {k}",
                q.name
            );
        }
    }
}

/// The files a reducer writes, by name.
fn written(m: &Map, r: &Reducer) -> Vec<(String, Vec<u8>)> {
    let dir = tempfile::tempdir().unwrap();
    let files = r
        .write(&m.spec, dir.path(), serde_json::json!({"backend": "test"}))
        .unwrap();
    files
        .iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            (name, std::fs::read(p).unwrap())
        })
        .collect()
}

/// A map split into 3 parts, each fed apart (in chunks of its own size) and its state saved as
/// JSON, loaded and merged: the same state, and the same files byte for byte, as one reducer fed
/// every row.
#[test]
fn saved_states_merge_into_the_files_of_the_unsplit_sweep() {
    let m = Map::new();
    let n = m.n();
    for req in requests() {
        let mut whole = Reducer::new(&m.spec, &req).unwrap();
        m.feed(&mut whole, 0, n, 7);
        let want = written(&m, &whole);
        let names: Vec<&str> = want.iter().map(|f| f.0.as_str()).collect();
        assert!(names.contains(&"reductions.json") && names.contains(&"pareto.csv"));
        let want_state = serde_json::to_string(&whole.state()).unwrap();
        for cuts in [[24, 48], [0, 1], [5, 70], [36, 36], [71, 72]] {
            let bounds = [0, cuts[0], cuts[1], n];
            let saved: Vec<String> = bounds
                .windows(2)
                .enumerate()
                .map(|(k, w)| {
                    let mut part = Reducer::new(&m.spec, &req).unwrap();
                    m.feed(&mut part, w[0], w[1], 1 + 4 * k);
                    serde_json::to_string(&part.state()).unwrap()
                })
                .collect();
            let load = || {
                saved
                    .iter()
                    .map(|s| serde_json::from_str::<State>(s).unwrap())
            };
            let merged = Reducer::from_states(&m.spec, &req, load()).unwrap();
            assert_eq!(
                serde_json::to_string(&merged.state()).unwrap(),
                want_state,
                "cuts {cuts:?}"
            );
            assert_eq!(written(&m, &merged), want, "cuts {cuts:?}");
            let dir = tempfile::tempdir().unwrap();
            let files = write_merged(
                &m.spec,
                &req,
                load(),
                dir.path(),
                serde_json::json!({"backend": "test"}),
            )
            .unwrap();
            for (p, (name, bytes)) in files.iter().zip(&want) {
                assert!(p.ends_with(name));
                assert_eq!(&std::fs::read(p).unwrap(), bytes, "{name}, cuts {cuts:?}");
            }
        }
    }
}

/// A state loads only into a reducer of its own request and columns.
#[test]
fn a_state_of_another_request_is_refused() {
    let m = Map::new();
    let reqs = requests();
    let mut r = Reducer::new(&m.spec, &reqs[0]).unwrap();
    m.feed(&mut r, 0, 10, 10);
    let e = Reducer::from_state(&m.spec, &reqs[1], r.state())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("the saved reductions are of another request (")
            && e.contains("\"top\":5")
            && e.contains("\"top\":10"),
        "{e}"
    );
    let mut other = r.state();
    other.columns.pop();
    let e = Reducer::from_state(&m.spec, &reqs[0], other)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("the saved reductions are of another set of columns"),
        "{e}"
    );
}

/// The registry names every file a reduced folder holds: a request of every kind writes each
/// kind's files (`kept.csv` streamed apart) and `reductions.json`, and nothing else.
#[test]
fn the_registry_names_the_files_each_kind_writes() {
    let m = Map::new();
    let mut r = Reducer::new(&m.spec, &requests()[0]).unwrap();
    m.feed(&mut r, 0, m.n(), 9);
    let mut got: Vec<String> = written(&m, &r).into_iter().map(|f| f.0).collect();
    got.insert(0, "kept.csv".into());
    let want: Vec<&str> = flapsweep::reduce::files().collect();
    assert_eq!(got, want);
    assert_eq!(
        flapsweep::reduce::kind_flags(),
        "--keep, --top, --pareto or --summary"
    );
}

/// `flapsweep params` lists every key of the registry as a key of `[output]`, in the format of
/// the spec's other keys.
#[test]
fn the_output_keys_are_listed_with_the_specs() {
    let listed = flapsweep::reduce::key_reference();
    for k in flapsweep::reduce::keys() {
        let head = format!("  [output] {} ", k.name);
        assert!(
            listed
                .lines()
                .any(|l| l.starts_with(&head) && l.ends_with(k.doc)),
            "{}:\n{listed}",
            k.name
        );
    }
}
