//! `flapsweep sweep` with reductions, through the real binary: the folder of answers against the
//! dense CSV map of the same spec (one-row chunks included), the `[output]` table of the spec,
//! and bad expressions refused before any work, leaving nothing behind.

mod common;

use common::{run_in, stderr, TempDir};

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
rotation_phase = [-0.1, 0.1]

[model]
translational = "dickinson1999"
rotational = "theory"
axis = [0.0, 0.5]
added_mass = true

[resolution]
time_samples = 16
blade_elements = 4
"#;

/// A CSV file's header and rows (as text fields).
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let head = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (head, rows)
}

fn ok(dir: &TempDir, args: &[&str]) {
    let o = run_in(dir.path(), args, &[]);
    assert!(
        o.status.success(),
        "flapsweep {}: {}",
        args.join(" "),
        stderr(&o)
    );
}

#[test]
fn reduced_folder_matches_the_dense_map() {
    let d = TempDir::new("cli-reduce");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "--backend",
            "cpu",
            "-q",
            "--out",
            "map.csv",
        ],
    );
    let (mhead, map) = read_csv(&d.join("map.csv"));
    let col = |n: &str| {
        mhead
            .iter()
            .position(|h| h.split(' ').next() == Some(n))
            .unwrap()
    };
    let f = |r: &Vec<String>, n: &str| r[col(n)].parse::<f64>().unwrap();
    for chunk in ["1", "5"] {
        let out = format!("red{chunk}");
        ok(
            &d,
            &[
                "sweep",
                "s.toml",
                "--backend",
                "cpu",
                "-q",
                "--chunk-rows",
                chunk,
                "--out",
                &out,
                "--keep",
                "lift_mean > 0 && alpha_mid_deg <= 30",
                "--top",
                "3",
                "--by",
                "lift_mean / power_mean",
                "--pareto",
                "max:lift_mean,min:power_mean",
                "--summary",
            ],
        );
        // kept.csv: the map's rows where the condition holds, each with its index first.
        let (khead, kept) = read_csv(&d.join(&format!("{out}/kept.csv")));
        assert_eq!(khead[0], "index");
        assert_eq!(
            &khead[1..],
            &mhead[..],
            "kept.csv has every column of the map"
        );
        let want: Vec<usize> = (0..map.len())
            .filter(|&i| f(&map[i], "lift_mean") > 0.0 && f(&map[i], "alpha_mid_deg") <= 30.0)
            .collect();
        assert!(!want.is_empty() && want.len() < map.len());
        let got: Vec<usize> = kept.iter().map(|r| r[0].parse().unwrap()).collect();
        assert_eq!(got, want, "chunks of {chunk}");
        for r in &kept {
            assert_eq!(
                &r[1..],
                &map[r[0].parse::<usize>().unwrap()][..],
                "same text as the map"
            );
        }
        // top.csv: rank, index, the objective, the row.
        let (_, top) = read_csv(&d.join(&format!("{out}/top.csv")));
        let mut order: Vec<usize> = (0..map.len()).collect();
        // Ranked among the kept rows only.
        let key = |i: usize| match want.contains(&i) {
            true => f(&map[i], "lift_mean") / f(&map[i], "power_mean"),
            false => f64::NEG_INFINITY,
        };
        order.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
        let got: Vec<usize> = top.iter().map(|r| r[1].parse().unwrap()).collect();
        assert_eq!(got, order[..3], "chunks of {chunk}");
        // pareto.csv: no listed point dominates another, and every kept row is dominated by or
        // equal to one listed.
        let (_, front) = read_csv(&d.join(&format!("{out}/pareto.csv")));
        // The objectives are f32 values of the CPU backend (written in full as f64).
        let pts: Vec<(f32, f32)> = front
            .iter()
            .map(|r| {
                (
                    r[1].parse::<f64>().unwrap() as f32,
                    r[2].parse::<f64>().unwrap() as f32,
                )
            })
            .collect();
        assert!(pts.len() >= 2);
        for r in &front {
            assert!(
                want.contains(&r[0].parse().unwrap()),
                "front rows are kept rows"
            );
        }
        for &i in &want {
            let (l, p) = (
                f(&map[i], "lift_mean") as f32,
                f(&map[i], "power_mean") as f32,
            );
            assert!(
                pts.iter().any(|q| q.0 >= l && q.1 <= p),
                "row {i} is covered"
            );
        }
        for a in &pts {
            assert!(
                !pts.iter().any(|b| b != a && b.0 >= a.0 && b.1 <= a.1),
                "{a:?} dominated"
            );
        }
        let js: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(&format!("{out}/summary.json"))).unwrap(),
        )
        .unwrap();
        let lift: Vec<f64> = map.iter().map(|r| f(r, "lift_mean")).collect();
        let max = lift.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(
            js["outputs"]["lift_mean"]["max"].as_f64().unwrap() as f32,
            max as f32
        );
        assert_eq!(
            js["outputs"]["lift_mean"]["index_of_max"],
            lift.iter().position(|x| *x == max).unwrap() as u64
        );
        assert_eq!(js["rows"], map.len() as u64);
    }
}

#[test]
fn the_output_table_of_the_spec_and_the_refusals() {
    let d = TempDir::new("cli-reduce-table");
    let spec = format!("{SPEC}\n[output]\ntop = 2\nby = \"lift_mean\"\nmin = true\n");
    std::fs::write(d.join("s.toml"), &spec).unwrap();
    ok(&d, &["sweep", "s.toml", "--backend", "cpu", "-q"]);
    let (_, top) = read_csv(&d.join("s.reduced/top.csv"));
    assert_eq!(
        top.len(),
        2,
        "the spec's top = 2, into the default folder s.reduced"
    );
    assert!(!d.join("s.reduced/summary.json").exists());
    // A flag overrides the table's key.
    ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "--backend",
            "cpu",
            "-q",
            "--force",
            "--top",
            "4",
        ],
    );
    let (_, top) = read_csv(&d.join("s.reduced/top.csv"));
    assert_eq!(top.len(), 4);

    std::fs::write(d.join("bad.toml"), format!("{SPEC}\n[output]\ntop = 0\n")).unwrap();
    let o = run_in(d.path(), &["sweep", "bad.toml", "--backend", "cpu"], &[]);
    assert!(
        stderr(&o).contains("bad.toml:")
            && stderr(&o).contains("output.top must be a whole number ≥ 1"),
        "{}",
        stderr(&o)
    );
    std::fs::write(
        d.join("bad.toml"),
        format!("{SPEC}\n[output]\nkeeep = \"x\"\n"),
    )
    .unwrap();
    let o = run_in(d.path(), &["sweep", "bad.toml", "--backend", "cpu"], &[]);
    assert!(
        stderr(&o).contains("unknown key `output.keeep`") && stderr(&o).contains("keep"),
        "{}",
        stderr(&o)
    );

    // Refused before any work: nothing is made.
    std::fs::write(d.join("p.toml"), SPEC).unwrap();
    ok(
        &d,
        &["sweep", "p.toml", "--backend", "cpu", "-q", "--summary"],
    );
    let before = d.listing();
    for (args, says) in [
        (
            vec!["--keep", "lift_mean > 1 &&"],
            "ends where a value was expected",
        ),
        (
            vec!["--keep", "lift > 1"],
            "unknown name `lift` at column 1; allowed are index, stroke_amplitude_deg",
        ),
        (vec!["--top", "3"], "--top needs --by"),
        (
            vec!["--summary", "--out", "x.npy"],
            "the output is a folder",
        ),
        (
            vec!["--summary", "--resume"],
            "--resume cannot continue a sweep with --keep",
        ),
        (
            vec!["--summary"],
            "holds p.reduced/summary.json of an earlier run",
        ),
    ] {
        let mut a = vec!["sweep", "p.toml", "--backend", "cpu"];
        a.extend(args);
        let o = run_in(d.path(), &a, &[]);
        assert!(
            !o.status.success() && stderr(&o).contains(says),
            "{a:?}: {}",
            stderr(&o)
        );
        assert!(
            !stderr(&o).contains("combinations ×"),
            "refused before the sweep: {}",
            stderr(&o)
        );
    }
    assert_eq!(d.listing(), before, "nothing made or changed");
}

/// `<circle` elements in an SVG: plotters draws each point as one.
fn circles(svg: &str) -> usize {
    svg.matches("<circle").count()
}

#[test]
fn plot_draws_a_front_over_the_kept_rows_or_alone() {
    let d = TempDir::new("cli-reduce-plot");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    let pareto = "max:lift_mean,min:power_mean";
    ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "-q",
            "--keep",
            "lift_mean > 0",
            "--pareto",
            pareto,
            "--out",
            "kept",
        ],
    );
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("kept/reductions.json")).unwrap())
            .unwrap();
    let (kept, points) = (
        rec["kept_rows"].as_u64().unwrap() as usize,
        rec["pareto_points"].as_u64().unwrap() as usize,
    );
    assert!(kept > points && points >= 2, "{rec}");
    for fig in ["front.png", "front.svg"] {
        let o = run_in(
            d.path(),
            &[
                "plot",
                "kept/pareto.csv",
                "--x",
                "min:power_mean",
                "--y",
                "lift_mean",
                "--out",
                fig,
            ],
            &[],
        );
        assert!(o.status.success(), "{fig}: {}", stderr(&o));
        let said = String::from_utf8_lossy(&o.stdout);
        assert!(
            said.contains(&format!("over all {kept} kept rows")),
            "{said}"
        );
        assert!(
            std::fs::metadata(d.join(fig)).unwrap().len() > 1000,
            "{fig}"
        );
    }
    let svg = std::fs::read_to_string(d.join("front.svg")).unwrap();
    assert!(svg.contains("kept designs") && svg.contains("Pareto front"));
    // Every kept row in grey, every front point in red, and one marker each in the legend.
    assert_eq!(circles(&svg), kept + points + 2);

    // Without --keep no dominated rows are stored: the front alone, and it says so.
    ok(
        &d,
        &[
            "sweep", "s.toml", "-q", "--pareto", pareto, "--out", "alone",
        ],
    );
    let o = run_in(
        d.path(),
        &["plot", "alone/pareto.csv", "--out", "alone.svg"],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("the front alone"));
    let svg = std::fs::read_to_string(d.join("alone.svg")).unwrap();
    assert!(!svg.contains("kept designs"));
    assert_eq!(circles(&svg), points + 1);

    // Refusals name the flag or the file and what is allowed.
    ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "-q",
            "--pareto",
            "max:lift_mean,min:power_mean,max:thrust_mean",
            "--out",
            "three",
        ],
    );
    for (args, says) in [
        (
            vec!["kept/pareto.csv", "--x", "thrust_mean", "--out", "f.png"],
            "--x thrust_mean: not an objective of kept/pareto.csv; its objectives are max:lift_mean, min:power_mean",
        ),
        (
            vec!["kept/pareto.csv", "--out", "f.jpg"],
            "--out f.jpg: the figure's name must end in .png, .svg or .pdf",
        ),
        (
            vec!["three/pareto.csv", "--out", "f.png"],
            "a front of 3 objectives",
        ),
    ] {
        let mut a = vec!["plot"];
        a.extend(args);
        let o = run_in(d.path(), &a, &[]);
        assert!(
            !o.status.success() && stderr(&o).contains(says),
            "{a:?}: {}",
            stderr(&o)
        );
        assert!(!d.join("f.png").exists() && !d.join("f.jpg").exists());
    }
}
