//! The pose pre-pass (`Gpu::share_poses`, on by default only on hardware adapters, so these
//! tests switch it on and off for lavapipe): where consecutive combinations of a grid share their
//! kinematics (`gpu::pose_run_len`: the fastest axes are not kinematic), `pose_main` computes
//! each run's poses once and the kernel loads them; every row is bit for bit the row without
//! sharing. Checked with chunks (and dispatches) that start and end mid-run, where sharing
//! happens (the hover map, a two-wing element loop, the forward workload) and where it never
//! does (the design workload: the fastest axis is kinematic, no pre-pass is dispatched). The
//! host's run rule is checked first, without a GPU.

mod common;

use flapsweep::backend::gpu::{is_kinematic, pose_run_len, Gpu, Runs};
use flapsweep::backend::row_width;
use flapsweep::core::params::Slot;
use flapsweep::spec::Spec;
use std::sync::{Mutex, OnceLock};

/// One GPU for every test of this binary (opening lavapipe and compiling the kernel is the slow
/// part); `None` only under `FLAPSWEEP_NO_GPU=1`.
fn gpu(test: &str) -> Option<std::sync::MutexGuard<'static, Gpu>> {
    static G: OnceLock<Option<Mutex<Gpu>>> = OnceLock::new();
    G.get_or_init(|| common::gpu(test).map(Mutex::new))
        .as_ref()
        .map(|m| m.lock().unwrap_or_else(|e| e.into_inner()))
}

/// `spec` with the given resolution (small, so lavapipe is quick).
fn small(text: &str, time_samples: usize, elements: usize) -> Spec {
    let mut t = String::new();
    for line in text.lines() {
        if line.starts_with("time_samples") {
            t += &format!("time_samples = {time_samples}\n");
        } else if line.starts_with("blade_elements") {
            t += &format!("blade_elements = {elements}\n");
        } else {
            t += line;
            t += "\n";
        }
    }
    let s = common::spec(&t);
    assert_eq!((s.time_samples, s.blade_elements), (time_samples, elements));
    s
}

/// Rows `start .. start + n` in chunks of `chunk`, sharing or not; with the runs the
/// pre-pass computed.
fn rows(g: &mut Gpu, share: bool, spec: &Spec, start: u64, n: u64, chunk: u64) -> (Vec<f32>, u64) {
    let before = g.share_poses;
    g.share_poses = share;
    let prep = g.prepare(spec).expect("prepare");
    let mut out = Vec::new();
    let mut pre_pass = 0;
    let mut s = start;
    while s < start + n {
        let k = chunk.min(start + n - s);
        out.extend(g.run_chunk(spec, &prep, s, k).expect("chunk runs"));
        pre_pass += g.last_pre_pass_runs();
        s += k;
    }
    g.share_poses = before;
    assert_eq!(out.len(), n as usize * row_width(spec.axes.len()));
    (out, pre_pass)
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The first row (and column) where two row sets differ, for the failure message.
fn first_difference(a: &[f32], b: &[f32], width: usize) -> String {
    match a
        .iter()
        .zip(b)
        .position(|(x, y)| x.to_bits() != y.to_bits())
    {
        Some(i) => format!(
            "row {} column {}: shared {} vs unshared {}",
            i / width,
            i % width,
            a[i],
            b[i]
        ),
        None => "none".into(),
    }
}

/// The runs a pre-pass computes for rows `start .. start + n` in chunks of `chunk` (and
/// dispatches within them no longer than `dispatch`).
fn expected_runs(len: u64, start: u64, n: u64, chunk: u64, dispatch: u64) -> u64 {
    let mut total = 0;
    let mut s = start;
    while s < start + n {
        let end = (s + chunk).min(start + n);
        let mut d = s;
        while d < end {
            let k = dispatch.min(end - d);
            total += Runs::of_chunk(len, d, k).count;
            d += k;
        }
        s = end;
    }
    total
}

/// Shared and unshared rows are identical and all valid; returns the runs the pre-pass
/// computed.
fn assert_same(g: &mut Gpu, spec: &Spec, start: u64, n: u64, chunk: u64) -> u64 {
    let (shared, runs) = rows(g, true, spec, start, n, chunk);
    let (alone, none) = rows(g, false, spec, start, n, chunk);
    assert_eq!(none, 0, "no pre-pass when sharing is off");
    let w = row_width(spec.axes.len());
    assert!(
        bits(&shared) == bits(&alone),
        "rows {start}..{} in chunks of {chunk}: first difference at {}",
        start + n,
        first_difference(&shared, &alone, w)
    );
    assert!(shared.chunks_exact(w).all(|r| r[w - 1] == 1.0), "all valid");
    runs
}

/// The hover map with its kinematic grid cut to `kept` values of the stroke amplitude.
fn hover_map() -> Spec {
    let text = flapsweep::spec::HOVER_MAP.replace(
        "stroke_amplitude_deg = { from = 60, to = 180, steps = 25 }",
        "stroke_amplitude_deg = [90.0, 150.0]",
    );
    small(&text, 24, 4)
}

#[test]
fn the_run_rule_on_the_host() {
    // Which slots are kinematic: the family, the frequency and the slots a family reads.
    for s in [
        Slot::Family,
        Slot::Frequency,
        Slot::StrokeAmplitude,
        Slot::AlphaMid,
    ] {
        assert!(is_kinematic(s), "{s:?}");
    }
    for s in [
        Slot::Axis,
        Slot::AddedMass,
        Slot::BodyYawRate,
        Slot::BodyVelocityX,
        Slot::Wings,
    ] {
        assert!(!is_kinematic(s), "{s:?}");
    }
    // The hover map: x̂0 (10 values) fastest, then the kinematic rotation shape.
    let hover = common::spec(flapsweep::spec::HOVER_MAP);
    assert_eq!(spec_last(&hover), "axis");
    assert_eq!(pose_run_len(&hover), 10);
    // The design workload: its fastest axis is kinematic.
    let design = common::spec(include_str!("../examples/bench-design.toml"));
    assert!(is_kinematic(design.axes.last().unwrap().slot));
    assert_eq!(pose_run_len(&design), 1);
    // Several trailing non-kinematic axes: their product.
    let forward = common::spec(include_str!("../examples/bench-forward.toml"));
    let trailing: u64 = forward
        .axes
        .iter()
        .rev()
        .take_while(|a| !is_kinematic(a.slot))
        .map(|a| a.values.len() as u64)
        .product();
    assert_eq!(pose_run_len(&forward), 20);
    assert_eq!(trailing, 20, "body velocity (2) × x̂0 (10)");
    // Random sampling draws every axis afresh.
    let random = common::spec(
        &(flapsweep::spec::HOVER_MAP.to_string()
            + "\n[sampling]\nmode = \"random\"\ncount = 100\nseed = 1\n"),
    );
    assert_eq!(pose_run_len(&random), 1);

    // A chunk starting mid-run: 997 combinations from 12,345 in runs of 10.
    let r = Runs::of_chunk(10, 12_345, 997);
    assert_eq!((r.len, r.offset, r.count), (10, 5, 101));
    assert_eq!(
        (r.first_gid(0), r.first_gid(1), r.first_gid(100)),
        (0, 5, 995)
    );
    for gid in 0..997 {
        let run = r.run_of(gid);
        assert_eq!(run, (gid + 5) / 10, "gid {gid}");
        assert!(r.first_gid(run) <= gid && gid < r.first_gid(run + 1));
        // Every combination of a run has the first's kinematic digits.
        assert_eq!((12_345 + r.first_gid(run)) / 10, (12_345 + gid) / 10);
    }
    // Aligned, and a chunk inside one run.
    assert_eq!(Runs::of_chunk(10, 120, 30).count, 3);
    assert_eq!(Runs::of_chunk(10, 121, 8).count, 1);
    assert_eq!(Runs::of_chunk(10, 121, 9).count, 1);
    assert_eq!(Runs::of_chunk(10, 121, 10).count, 2);
    assert_eq!(Runs::of_chunk(10, 121, 0).count, 0);
}

fn spec_last(s: &Spec) -> &'static str {
    s.axes.last().unwrap().name()
}

#[test]
fn hover_map_rows_are_the_same_shared_or_not() {
    let Some(mut g) = gpu("hover_map_rows_are_the_same_shared_or_not") else {
        return;
    };
    let spec = hover_map();
    assert_eq!(pose_run_len(&spec), 10);
    assert!(spec.combinations() > 12_345 + 3 * 997 + 7);
    // Chunks of 997 from 12,345: every chunk starts and ends mid-run.
    let runs = assert_same(&mut g, &spec, 12_345, 3 * 997 + 7, 997);
    assert_eq!(runs, expected_runs(10, 12_345, 3 * 997 + 7, 997, u64::MAX));
    assert!(runs < (3 * 997 + 7) / 5, "shared: {runs} runs");
    // A chunk inside one run, and chunks shorter than a run.
    assert_eq!(assert_same(&mut g, &spec, 41, 8, 8), 1);
    assert_same(&mut g, &spec, 3, 17, 3);
    // Dispatches of 64 rows inside chunks of 1,000: runs straddle the dispatches too.
    let before = g.max_work_per_dispatch;
    g.max_work_per_dispatch = 64 * 24 * 4 * 2;
    let runs = assert_same(&mut g, &spec, 7, 2_000, 1_000);
    g.max_work_per_dispatch = before;
    assert_eq!(runs, expected_runs(10, 7, 2_000, 1_000, 64));
}

#[test]
fn two_wings_element_loop_rows_are_the_same_shared_or_not() {
    let Some(mut g) = gpu("two_wings_element_loop_rows_are_the_same_shared_or_not") else {
        return;
    };
    // Two wings in forward flight (the element loop, the left wing mirrored) with a body yaw
    // rate and the added-mass switch varying fastest: runs of 3 × 2 = 6.
    let text = format!(
        "{}\n[body]\nbody_velocity_x_m_s = 0.05\nhinge_y_m = -0.01\nbody_yaw_rate_deg_s = [-20.0, 0.0, 35.0]\n",
        flapsweep::spec::HOVER_MAP
            .replace("axis = { from = 0.0, to = 0.75, steps = 10 }", "axis = 0.25\nwings = 2")
            .replace("added_mass = true", "added_mass = [false, true]")
    );
    let spec = small(&text, 20, 3);
    assert_eq!(pose_run_len(&spec), 6);
    assert!(
        !flapsweep::core::model::collapses(&flapsweep::core::model::Consts::new(&spec.params(0))),
        "the element loop"
    );
    let runs = assert_same(&mut g, &spec, 1_001, 2 * 331 + 9, 331);
    assert_eq!(runs, expected_runs(6, 1_001, 2 * 331 + 9, 331, u64::MAX));
}

#[test]
fn forward_rows_are_the_same_shared_or_not() {
    let Some(mut g) = gpu("forward_rows_are_the_same_shared_or_not") else {
        return;
    };
    // Body velocity (2) × x̂0 (10) fastest: runs of 20.
    let spec = small(include_str!("../examples/bench-forward.toml"), 16, 3);
    assert_eq!(pose_run_len(&spec), 20);
    let runs = assert_same(&mut g, &spec, 30_013, 2 * 613 + 11, 613);
    assert_eq!(runs, expected_runs(20, 30_013, 2 * 613 + 11, 613, u64::MAX));
}

#[test]
fn design_rows_never_share_and_are_the_same() {
    let Some(mut g) = gpu("design_rows_never_share_and_are_the_same") else {
        return;
    };
    // The fastest axis is kinematic: every combination has its own kinematics, and no
    // pre-pass is dispatched.
    let spec = small(include_str!("../examples/bench-design.toml"), 24, 4);
    assert_eq!(pose_run_len(&spec), 1);
    assert_eq!(assert_same(&mut g, &spec, 77, 2 * 513 + 3, 513), 0);
}

/// `sweep --pose-pre-pass on|off` on the GPU: the same bytes either way, and the first line
/// says which way it ran; on the CPU the flag is said to have no effect.
#[test]
fn the_cli_switch_gives_the_same_file_and_says_which_way_it_ran() {
    let Some(backend) = common::gpu_backend() else {
        return;
    };
    let text = flapsweep::spec::HOVER_MAP
        .replace(
            "stroke_amplitude_deg = { from = 60, to = 180, steps = 25 }",
            "stroke_amplitude_deg = [90.0, 150.0]",
        )
        .replace("time_samples = 128", "time_samples = 24")
        .replace("blade_elements = 16", "blade_elements = 4");
    assert!(pose_run_len(&common::spec(&text)) >= 2, "the spec shares");
    let d = common::TempDir::new("pose-pre-pass");
    std::fs::write(d.path().join("s.toml"), &text).unwrap();
    let mut bytes = Vec::new();
    for way in ["on", "off"] {
        let out = format!("{way}.npy");
        let o = common::run_in(
            d.path(),
            &[
                "sweep",
                "s.toml",
                "--backend",
                &backend,
                "--pose-pre-pass",
                way,
                "--out",
                &out,
            ],
            &[],
        );
        let err = common::stderr(&o);
        assert!(o.status.success(), "{err}");
        assert!(err.contains(&format!("pose pre-pass {way}")), "{err}");
        bytes.push(std::fs::read(d.path().join(&out)).unwrap());
    }
    assert!(bytes[0] == bytes[1], "the pre-pass changed the output");
    let o = common::run_in(
        d.path(),
        &[
            "sweep",
            "s.toml",
            "--backend",
            "cpu",
            "--pose-pre-pass",
            "on",
            "--out",
            "c.npy",
        ],
        &[],
    );
    let err = common::stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("--pose-pre-pass has no effect here"), "{err}");
}
