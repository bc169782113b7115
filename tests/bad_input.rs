//! Bad input: a table of bad inputs, each run through the real binary in a fresh
//! folder. Every case must exit with status 1 (not a panic's 101, not a signal), print exactly
//! one line — `error: …` naming the file, the key (with line:column for TOML), the value and
//! what is allowed — print nothing on stdout, and leave no file behind (no output, no sidecar,
//! no `.partial`, no manifest, no probe file).
//!
//! `cargo test --test bad_input -- --nocapture` prints the table of cases and their messages.

mod common;
use common::*;
use flapsweep::app::reproduce;
use std::path::Path;

/// One bad input.
struct Case {
    name: &'static str,
    /// The spec written to `s.toml` (none: no spec file is written).
    spec: Option<&'static str>,
    args: Vec<String>,
    /// Made before the run, and expected to be there unchanged afterwards.
    setup: fn(&Path),
    /// Each must appear in the message.
    expect: Vec<&'static str>,
}

const BASE: &str =
    "[kinematics]\nfamily = \"sinusoid\"\n[resolution]\ntime_samples = 8\nblade_elements = 4\n";

fn nothing(_: &Path) {}

/// The MFI wing (MFI eq. 9) with a measured axis column.
fn write_le_csv(d: &Path) {
    std::fs::write(
        d.join("w.csv"),
        "r_mm,chord_mm,x_le_mm\n3,2,0.5\n8,4,1.2\n11,0,0.1\n",
    )
    .unwrap()
}

fn sweep(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "sweep",
        "s.toml",
        "--out",
        "o.npy",
        "--backend",
        "cpu",
        "-q",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn args(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

fn case(name: &'static str, spec: &'static str, expect: &[&'static str]) -> Case {
    Case {
        name,
        spec: Some(spec),
        args: sweep(&[]),
        setup: nothing,
        expect: expect.to_vec(),
    }
}

/// A small grid map `m.npy` (3 × 2 nodes and two coefficient sets), for `table export`.
fn grid_map(d: &Path) {
    map_of(d, "");
}

/// A map of 12 random points `m.npy` (not a grid).
fn random_map(d: &Path) {
    map_of(d, "[sampling]\nmode = \"random\"\ncount = 12\n");
}

/// A map of 12 Sobol' points `m.npy` (not a grid).
fn sobol_map(d: &Path) {
    map_of(d, "[sampling]\nmode = \"sobol\"\ncount = 12\n");
}

fn map_of(d: &Path, sampling: &str) {
    let spec = format!(
        "[kinematics]\nfamily = \"berman-wang\"\nstroke_amplitude_deg = {{ from = 100, to = 140, steps = 3 }}\nalpha_mid_deg = [30, 45]\n[model]\ntranslational = [\"dickinson1999\", \"wang2004\"]\n[resolution]\ntime_samples = 8\nblade_elements = 4\n{sampling}"
    );
    std::fs::write(d.join("g.toml"), spec).unwrap();
    let o = run_in(
        d,
        &[
            "sweep",
            "g.toml",
            "--out",
            "m.npy",
            "--backend",
            "cpu",
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A map `m.npy` over 7 continuous axes of 2 nodes (more than a C table takes).
fn seven_axis_map(d: &Path) {
    let spec = "[kinematics]\nfamily = \"sinusoid\"\nfrequency_hz = [0.1, 0.2]\nstroke_amplitude_deg = [100, 140]\nrotation_phase = [0, 0.1]\nstroke_offset_deg = [0, 5]\nrotation_amplitude_deg = [40, 50]\n[fluid]\ndensity_kg_m3 = [800, 900]\n[model]\naxis = [0.1, 0.2]\n[resolution]\ntime_samples = 8\nblade_elements = 4\n";
    std::fs::write(d.join("g.toml"), spec).unwrap();
    let o = run_in(
        d,
        &[
            "sweep",
            "g.toml",
            "--out",
            "m.npy",
            "--backend",
            "cpu",
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `flapsweep table export m.npy ARGS`.
fn export(extra: &[&str]) -> Vec<String> {
    let mut v = args(&["table", "export", "m.npy"]);
    v.extend(args(extra));
    v
}

/// A `table export` case on the map `setup` makes.
fn export_case(
    name: &'static str,
    setup: fn(&Path),
    extra: &[&str],
    expect: &[&'static str],
) -> Case {
    Case {
        name,
        spec: None,
        args: export(extra),
        setup,
        expect: expect.to_vec(),
    }
}

fn cases() -> Vec<Case> {
    let mut v = vec![
        case("malformed TOML", "[wing\npreset = 1\n", &["s.toml:1:6", "malformed TOML", "expected"]),
        case("malformed TOML (unclosed string)", "[kinematics]\nfamily = \"sinusoid\n", &["s.toml:2:", "malformed TOML"]),
        case("unknown key", "[kinematics]\nfrequncy_hz = 1.0\n", &["s.toml:2:1", "kinematics.frequncy_hz", "did you mean `frequency_hz`", "flapsweep params"]),
        case("unknown wing key", "[wing]\npresett = \"robofly\"\n", &["s.toml:2:1", "wing.presett", "did you mean `preset`"]),
        case("unknown section", "[kinematic]\nfrequency_hz = 1.0\n", &["s.toml:1:2", "unknown section `kinematic`", "did you mean `kinematics`"]),
        case("section given as a value", "fluid = 5\n", &["s.toml:1:9", "`fluid` must be a table", "not 5"]),
        case("unknown range key", "[kinematics]\nfrequency_hz = { from = 1, to = 2, stesp = 3 }\n", &["s.toml:2:", "stesp", "did you mean `step"]),
        case("wrong type (string for number)", "[kinematics]\nfrequency_hz = \"fast\"\n", &["s.toml:2:16", "kinematics.frequency_hz", "\"fast\"", "must be a number"]),
        case("wrong type (number for bool)", "[model]\nadded_mass = 1\n", &["s.toml:2:14", "model.added_mass", "must be true or false", "not 1"]),
        case("wrong type (float for count)", "[resolution]\nblade_elements = 2.5\n", &["s.toml:2:18", "resolution.blade_elements", "2.5", "whole number from 1 to 1024"]),
        case("missing key: planform without length_m", "[wing]\nplanform = \"rectangular\"\nmean_chord_m = 0.1\n", &["s.toml:2:12", "wing.length_m", "> 0 m"]),
        case("missing key: beta planform without r2_hat", "[wing]\nplanform = \"beta\"\nr1_hat = 0.5\nlength_m = 0.1\nmean_chord_m = 0.02\n", &["s.toml:2:12", "wing.r2_hat", "0 … 1"]),
        case("missing key: random sampling without count", "[sampling]\nmode = \"random\"\n", &["s.toml:2:8", "sampling.count", "≥ 1"]),
        case("missing key: range without to", "[kinematics]\nfrequency_hz = { from = 1, steps = 3 }\n", &["s.toml:2:16", "kinematics.frequency_hz", "needs `to`"]),
        case("NaN frequency", "[kinematics]\nfrequency_hz = nan\n", &["s.toml:2:16", "kinematics.frequency_hz = NaN", "finite", "> 0 Hz"]),
        case("infinite wing length", "[wing]\nlength_m = inf\n", &["s.toml:2:12", "wing.length_m = inf", "finite", "> 0 m"]),
        case("-infinite density", "[fluid]\ndensity_kg_m3 = -inf\n", &["s.toml:2:17", "fluid.density_kg_m3 = -inf", "> 0 kg/m^3"]),
        case("negative wing length", "[wing]\nlength_m = -0.1\n", &["s.toml:2:12", "wing.length_m = -0.1", "must be > 0 m"]),
        case("zero wing length", "[wing]\nlength_m = 0\n", &["s.toml:2:12", "wing.length_m = 0", "must be > 0 m"]),
        case("zero mean chord", "[wing]\nmean_chord_m = 0.0\n", &["s.toml:2:16", "wing.mean_chord_m = 0", "must be > 0 m"]),
        case("zero frequency", "[kinematics]\nfrequency_hz = 0\n", &["s.toml:2:16", "kinematics.frequency_hz = 0", "must be > 0 Hz"]),
        case("negative frequency in a list", "[kinematics]\nfrequency_hz = [1, 2, -3]\n", &["s.toml:2:23", "kinematics.frequency_hz = -3", "must be > 0 Hz"]),
        case("zero density", "[fluid]\ndensity_kg_m3 = 0.0\n", &["s.toml:2:17", "fluid.density_kg_m3 = 0", "must be > 0 kg/m^3"]),
        case("negative viscosity", "[fluid]\nkinematic_viscosity_m2_s = -1e-5\n", &["s.toml:2:28", "fluid.kinematic_viscosity_m2_s = -0.00001", "must be > 0 m^2/s"]),
        case("zero time samples", "[resolution]\ntime_samples = 0\n", &["s.toml:2:16", "resolution.time_samples = 0", "from 1 to 65536"]),
        case("negative blade elements", "[resolution]\nblade_elements = -3\n", &["s.toml:2:18", "resolution.blade_elements = -3", "from 1 to 1024"]),
        case("too many blade elements", "[resolution]\nblade_elements = 5000\n", &["s.toml:2:18", "resolution.blade_elements = 5000", "from 1 to 1024"]),
        case("steps = 0", "[kinematics]\nfrequency_hz = { from = 1, to = 2, steps = 0 }\n", &["s.toml:2:44", "kinematics.frequency_hz.steps = 0", "must be ≥ 1"]),
        case("range end out of range", "[kinematics]\nfrequency_hz = { from = 1, to = -2, steps = 3 }\n", &["s.toml:2:16", "kinematics.frequency_hz = -2", "must be > 0 Hz", "in `to`"]),
        case("from > to with positive step", "[kinematics]\nfrequency_hz = { from = 2, to = 1, step = 0.1 }\n", &["s.toml:2:43", "kinematics.frequency_hz", "from = 2, to = 1 with step = 0.1", "sign of to − from"]),
        case("step = 0", "[kinematics]\nfrequency_hz = { from = 1, to = 2, step = 0 }\n", &["s.toml:2:43", "kinematics.frequency_hz.step = 0", "non-zero"]),
        case("log axis through zero", "[kinematics]\nstroke_offset_deg = { from = -10, to = 10, steps = 5, spacing = \"log\" }\n", &["s.toml:2:21", "kinematics.stroke_offset_deg", "log axis must stay above 0", "from -10 to 10"]),
        case("log axis from zero", "[kinematics]\nstroke_amplitude_deg = { from = 0, to = 100, steps = 5, spacing = \"log\" }\n", &["s.toml:2:24", "kinematics.stroke_amplitude_deg", "log axis must stay above 0"]),
        case("unknown spacing", "[kinematics]\nfrequency_hz = { from = 1, to = 2, steps = 3, spacing = \"exp\" }\n", &["s.toml:2:", "spacing must be \"linear\" or \"log\"", "\"exp\""]),
        case("unknown wing preset", "[wing]\npreset = \"bumblebee\"\n", &["s.toml:2:10", "wing.preset", "\"bumblebee\"", "robofly, mfi, drosophila"]),
        case("unknown kinematics preset", "[kinematics]\npreset = \"Z\"\n", &["s.toml:2:10", "kinematics.preset", "`Z`", "A, B, C, D, E, F, G and H"]),
        case("unknown family", "[kinematics]\nfamily = \"sinusiod\"\n", &["s.toml:2:10", "kinematics.family = \"sinusiod\"", "did you mean `sinusoid`", "\"berman-wang\""]),
        case("unknown model name", "[model]\ntranslational = \"dickinson\"\n", &["s.toml:2:17", "model.translational = \"dickinson\"", "dickinson1999", "whitney-wood2010"]),
        case("unknown rotational model", "[model]\nrotational = \"thoery\"\n", &["s.toml:2:14", "model.rotational = \"thoery\"", "did you mean `theory`"]),
        case("unknown sampling mode", "[sampling]\nmode = \"sobel\"\ncount = 10\n", &["s.toml:2:8", "sampling.mode = \"sobel\"", "did you mean `sobol`"]),
        case("categorical range", "[model]\ntranslational = { from = 0, to = 2, steps = 3 }\n", &["s.toml:2:17", "model.translational is categorical"]),
        case("undefined kinematics: stroke_shape_k = 1", "[kinematics]\nfamily = \"berman-wang\"\nstroke_shape_k = 1\n", &["s.toml:3:18", "kinematics.stroke_shape_k = 1", "must be < 1", "acceleration is infinite"]),
        case("undefined kinematics on an axis: K in [0.5, 1]", "[kinematics]\nfamily = \"berman-wang\"\nstroke_shape_k = [0.5, 1.0]\n", &["s.toml:3:18", "kinematics.stroke_shape_k = 1", "must be < 1", "at stroke_shape_k = 1"]),
        case("fourier family without coefficients", "[kinematics]\nfamily = \"fourier\"\n", &["s.toml:2:10", "kinematics.family = \"fourier\" needs `fourier"]),
        case("rotation duration 0", "[kinematics]\nfamily = \"sane-dickinson\"\nrotation_duration = 0\n", &["s.toml:3:21", "kinematics.rotation_duration = 0", "must be ≥ 0.001"]),
        Case {
            name: "sweep larger than --max-combinations",
            spec: Some("[kinematics]\nstroke_amplitude_deg = { from = 10, to = 100, steps = 1000 }\nrotation_amplitude_deg = { from = 10, to = 80, steps = 1000 }\n"),
            args: sweep(&["--max-combinations", "1000"]),
            setup: nothing,
            expect: vec!["s.toml", "1000000 combinations", "--max-combinations 1000"],
        },
        Case {
            name: "default --max-combinations guards 10^12",
            spec: Some("[kinematics]\nstroke_amplitude_deg = { from = 10, to = 100, steps = 10000 }\nrotation_amplitude_deg = { from = 10, to = 80, steps = 10000 }\nfrequency_hz = { from = 1, to = 80, steps = 10000 }\n"),
            args: sweep(&[]),
            setup: nothing,
            expect: vec!["s.toml", "1000000000000 combinations", "--max-combinations 10000000000"],
        },
        case("steps beyond any memory (10^12)", "[kinematics]\nfrequency_hz = { from = 1, to = 2, steps = 1000000000000 }\n", &["s.toml:2:44", "kinematics.frequency_hz.steps = 1000000000000", "at most 100000000 values"]),
        case("tiny step (10^9 values)", "[kinematics]\nfrequency_hz = { from = 1, to = 2, step = 1e-9 }\n", &["s.toml:2:43", "kinematics.frequency_hz", "more than one axis may have"]),
        case("grid beyond 2^64 combinations", "[kinematics]\nfrequency_hz = { from = 1, to = 2, steps = 10000 }\nstroke_amplitude_deg = { from = 1, to = 2, steps = 10000 }\nrotation_amplitude_deg = { from = 1, to = 2, steps = 10000 }\nrotation_phase = { from = 0, to = 0.2, steps = 10000 }\nstroke_offset_deg = { from = 1, to = 2, steps = 10000 }\n", &["s.toml", "more than 2⁶⁴ combinations", "frequency_hz (10000)"]),
        Case {
            name: "spec file missing",
            spec: None,
            args: sweep(&[]),
            setup: nothing,
            expect: vec!["s.toml", "cannot read the spec", "No such file"],
        },
        Case {
            name: "output exists (no --force)",
            spec: Some(BASE),
            args: sweep(&[]),
            setup: |d| std::fs::write(d.join("o.npy"), b"previous").unwrap(),
            expect: vec!["--out o.npy", "exists", "--force"],
        },
        Case {
            name: "output's sidecar exists (no --force)",
            spec: Some(BASE),
            args: sweep(&[]),
            setup: |d| std::fs::write(d.join("o.json"), b"previous").unwrap(),
            expect: vec!["--out o.npy", "sidecar o.json exists", "--force"],
        },
        Case {
            name: "output is a directory",
            spec: Some(BASE),
            args: sweep(&["--force"]),
            setup: |d| std::fs::create_dir(d.join("o.npy")).unwrap(),
            expect: vec!["--out o.npy", "is a directory"],
        },
        Case {
            name: "output under a missing folder",
            spec: Some(BASE),
            args: args(&["sweep", "s.toml", "--out", "nope/o.npy", "--backend", "cpu", "-q"]),
            setup: nothing,
            expect: vec!["--out nope/o.npy", "the folder nope does not exist"],
        },
        Case {
            name: "output not writable (/proc)",
            spec: Some(BASE),
            args: args(&["sweep", "s.toml", "--out", "/proc/flapsweep-o.npy", "--backend", "cpu", "-q"]),
            setup: nothing,
            expect: vec!["--out /proc/flapsweep-o.npy", "cannot write in /proc"],
        },
        Case {
            name: "output with a wrong extension",
            spec: Some(BASE),
            args: args(&["sweep", "s.toml", "--out", "o.txt", "--backend", "cpu", "-q"]),
            setup: nothing,
            expect: vec!["--out o.txt", "must end in .npy or .csv"],
        },
        Case {
            name: "full disk (/dev/full)",
            spec: Some(BASE),
            args: args(&["sweep", "s.toml", "--out", "/dev/full", "--force", "--backend", "cpu", "-q"]),
            setup: nothing,
            expect: vec!["writing /dev/full", "no space left"],
        },
        Case {
            name: "full disk, CSV (/dev/full)",
            spec: Some(BASE),
            args: args(&["trace", "s.toml", "--out", "/dev/full", "--force"]),
            setup: nothing,
            expect: vec!["writing /dev/full", "no space left"],
        },
        Case {
            name: "device output without --force",
            spec: Some(BASE),
            args: args(&["sweep", "s.toml", "--out", "/dev/full", "--backend", "cpu", "-q"]),
            setup: nothing,
            expect: vec!["--out /dev/full", "exists", "--force"],
        },
        Case {
            name: "--chunk-rows 0",
            spec: Some(BASE),
            args: sweep(&["--chunk-rows", "0"]),
            setup: nothing,
            expect: vec!["--chunk-rows 0", "must be ≥ 1"],
        },
        Case {
            name: "trace output exists (no --force)",
            spec: Some(BASE),
            args: args(&["trace", "s.toml", "--out", "t.csv"]),
            setup: |d| std::fs::write(d.join("t.csv"), b"previous").unwrap(),
            expect: vec!["--out t.csv", "exists", "--force"],
        },
        Case {
            name: "trace of a sweep without --index",
            spec: Some("[kinematics]\nfrequency_hz = [1, 2]\n"),
            args: args(&["trace", "s.toml", "--out", "t.csv"]),
            setup: nothing,
            expect: vec!["s.toml", "2 combinations", "--index"],
        },
        Case {
            name: "trace --index out of range",
            spec: Some("[kinematics]\nfrequency_hz = [1, 2]\n"),
            args: args(&["trace", "s.toml", "--out", "t.csv", "--index", "2"]),
            setup: nothing,
            expect: vec!["--index 2", "out of range", "0 … 1"],
        },
        // One source of the rotation axis (docs/MODEL.md §3), and a tabulated wing's size is
        // its table's: each conflict is refused, naming both keys.
        // The axis line's own check (AxisLine::validate), placed at the field.
        case(
            "wing.axis_line with a point not finite",
            "[wing]\npreset = \"mfi\"\naxis_line = { angle_deg = 5.0, point_m = [nan, -0.001] }\n",
            &["s.toml:3:42", "wing.axis_line.point_m", "must be finite"],
        ),
        case(
            "wing.axis_line at 90 degrees",
            "[wing]\npreset = \"mfi\"\naxis_line = { angle_deg = 90.0, point_m = [0.0, -0.001] }\n",
            &["s.toml:3:27", "wing.axis_line.angle_deg = 90", "between −90 and 90"],
        ),
        case(
            "model.axis with wing.axis_line",
            "[wing]\npreset = \"mfi\"\naxis_line = { angle_deg = 5.0, point_m = [0.0, -0.001] }\n[model]\naxis = 0.3\n",
            &["s.toml:5:1", "model.axis", "wing.axis_line", "keep one"],
        ),
        Case {
            name: "model.axis with an x_le_m column",
            spec: Some("[wing]\ncsv = \"w.csv\"\n[model]\naxis = [0.2, 0.3]\n"),
            args: sweep(&[]),
            setup: write_le_csv,
            expect: vec!["s.toml:4:1", "model.axis", "x_le_m column of wing.csv", "keep one"],
        },
        Case {
            name: "wing.axis_line with an x_le_m column",
            spec: Some("[wing]\ncsv = \"w.csv\"\naxis_line = { angle_deg = 5.0, point_m = [0.0, -0.001] }\n"),
            args: sweep(&[]),
            setup: write_le_csv,
            expect: vec!["s.toml:3:1", "wing.axis_line", "x_le_m column", "w.csv"],
        },
        Case {
            name: "wing.length_m on a tabulated wing",
            spec: Some("[wing]\ncsv = \"w.csv\"\nlength_m = 0.02\n"),
            args: sweep(&[]),
            setup: write_le_csv,
            expect: vec!["s.toml:3:1", "wing.length_m", "wing.csv", "R = 0.011 m", "scale the r, chord and x_le columns"],
        },
        Case {
            name: "wing.mean_chord_m on a tabulated wing",
            spec: Some("[wing]\ncsv = \"w.csv\"\nmean_chord_m = { from = 0.001, to = 0.003, steps = 3 }\n"),
            args: sweep(&[]),
            setup: write_le_csv,
            expect: vec!["s.toml:3:1", "wing.mean_chord_m", "wing.csv", "c̄ = S/R"],
        },
        case(
            "flight speed with a stroke-plane body velocity",
            "[fluid]\nflight_speed_m_s = 2.0\n[body]\nbody_velocity_x_m_s = 1.0\n",
            &["s.toml:2:1", "fluid.flight_speed_m_s", "body.body_velocity_x_m_s", "not both"],
        ),
        case(
            "climb angle with a stroke-plane body velocity",
            "[fluid]\nclimb_angle_deg = [0, 10]\n[body]\nbody_velocity_z_m_s = 0.1\n",
            &["s.toml:2:1", "fluid.climb_angle_deg", "body.body_velocity_z_m_s", "not both"],
        ),
        case(
            "stroke plane angle out of range",
            "[body]\nstroke_plane_angle_deg = 95\n",
            &["s.toml:2:26", "body.stroke_plane_angle_deg = 95", "≤ 90 deg"],
        ),
        export_case(
            "export: a quantity not in the map",
            grid_map,
            &["--format", "c", "--quantities", "lift_mean,drag", "--out", "x"],
            &["--quantities drag", "not a quantity of this map", "lift_mean, thrust_mean"],
        ),
        export_case(
            "export: a random sample",
            random_map,
            &["--format", "c", "--quantities", "lift_mean", "--out", "x"],
            &["m.npy: a random sample of 12 points", "not a grid", "sampling.mode = \"grid\""],
        ),
        export_case(
            "export: a Sobol' sample",
            sobol_map,
            &["--format", "mat", "--out", "x"],
            &["m.npy: a sobol sample of 12 points", "not a grid", "sampling.mode = \"grid\""],
        ),
        export_case(
            "export: a degree the nodes cannot support",
            grid_map,
            &["--format", "surrogate", "--degree", "2", "--quantities", "lift_mean", "--at", "translational=wang2004", "--out", "x"],
            &["--degree 2", "alpha_mid_deg", "at most 1", "--degree ≤ 1"],
        ),
        export_case(
            "export: a surrogate without --degree",
            grid_map,
            &["--format", "surrogate", "--quantities", "lift_mean", "--out", "x"],
            &["--format surrogate needs --degree N"],
        ),
        export_case(
            "export: an output name that is not a C identifier",
            grid_map,
            &["--format", "c", "--quantities", "lift_mean", "--at", "translational=wang2004", "--out", "lift-map"],
            &["--out lift-map", "not a C identifier", "letter followed by letters, digits or _"],
        ),
        export_case(
            "export: an unknown format",
            grid_map,
            &["--format", "hdf5", "--out", "x"],
            &["--format hdf5", "allowed are c, surrogate, mat"],
        ),
        export_case(
            "export: an unknown element type",
            grid_map,
            &["--format", "c", "--dtype", "f64", "--quantities", "lift_mean", "--out", "x"],
            &["--dtype f64", "allowed are f32, f16, i16"],
        ),
        export_case(
            "export: a categorical axis kept",
            grid_map,
            &["--format", "c", "--quantities", "lift_mean", "--axes", "alpha_mid_deg,translational", "--out", "x"],
            &["--axes", "translational", "categorical", "--at translational=VALUE"],
        ),
        export_case(
            "export: a categorical axis neither kept nor fixed",
            grid_map,
            &["--format", "c", "--quantities", "lift_mean", "--out", "x"],
            &["--at", "translational", "dickinson1999, wang2004", "give --at translational=VALUE"],
        ),
        export_case(
            "export: a fixed value outside the map",
            grid_map,
            &["--format", "c", "--quantities", "lift_mean", "--axes", "alpha_mid_deg", "--at", "translational=wang2004,stroke_amplitude_deg=150", "--out", "x"],
            &["--at stroke_amplitude_deg=150", "outside the map", "100 … 140"],
        ),
        export_case(
            "export: more axes than a C table takes",
            seven_axis_map,
            &["--format", "c", "--quantities", "lift_mean", "--out", "x"],
            &["7 axes kept", "at most 6", "--axes", "--at"],
        ),
        export_case(
            "export: an existing output",
            |d| {
                grid_map(d);
                std::fs::write(d.join("x.c"), "/* mine */").unwrap();
            },
            &["--format", "c", "--quantities", "lift_mean", "--at", "translational=wang2004", "--out", "x"],
            &["x.c exists", "--force"],
        ),
        Case {
            name: "wing without --preset or --csv",
            spec: None,
            args: args(&["wing"]),
            setup: nothing,
            expect: vec!["--preset", "robofly, mfi, drosophila", "--csv"],
        },
        Case {
            name: "unknown reproduce result",
            spec: None,
            args: args(&["reproduce", "sd2002", "--out-dir", "o"]),
            setup: nothing,
            // Every registered result is offered, and `all`.
            expect: reproduce::names()
                .chain(["`sd2002`", "or all"])
                .collect(),
        },
    ];
    // Permission bits do not stop root (CI runs as root): test a read-only folder only as a
    // normal user.
    if !is_root() {
        v.push(Case {
            name: "output in a read-only folder",
            spec: Some(BASE),
            args: args(&[
                "sweep",
                "s.toml",
                "--out",
                "ro/o.npy",
                "--backend",
                "cpu",
                "-q",
            ]),
            setup: |d| {
                std::fs::create_dir(d.join("ro")).unwrap();
                let st = std::process::Command::new("chmod")
                    .arg("a-w")
                    .arg(d.join("ro"))
                    .status()
                    .unwrap();
                assert!(st.success());
            },
            expect: vec!["--out ro/o.npy", "cannot write in ro"],
        });
    }
    // Input limits: value counts, spans and nesting depths checked when the input is read,
    // options bounded, results that overflow refused (each once crashed or wrote a wrong map).
    let deep = |n: usize| format!("{}lift_mean{}", "(".repeat(n), ")".repeat(n));
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let reduce = |extra: Vec<String>| {
        let mut a = args(&["sweep", "s.toml", "--backend", "cpu", "-q"]);
        a.extend(extra);
        a
    };
    let tiny_step = "[kinematics]\nstroke_amplitude_deg = { from = 10, to = 20, step = 1e-20 }\n";
    let on_tiny_step = |name: &'static str, a: &[&str]| Case {
        name,
        spec: Some(tiny_step),
        args: args(a),
        setup: nothing,
        expect: vec![
            "s.toml:2:53",
            "kinematics.stroke_amplitude_deg.step = 0.00000000000000000001",
            "1.000e21 values",
            "more than one axis may have",
        ],
    };
    v.extend([
        case("tiny step: more values than a u64 counts", tiny_step, &["s.toml:2:53", "kinematics.stroke_amplitude_deg.step", "1.000e21 values", "more than one axis may have (100000000"]),
        on_tiny_step("tiny step into a Zarr store", &["sweep", "s.toml", "--out", "o.zarr", "--backend", "cpu", "-q"]),
        on_tiny_step("tiny step: trace", &["trace", "s.toml", "--out", "t.csv"]),
        on_tiny_step("tiny step: sensitivity", &["sensitivity", "s.toml", "--backend", "cpu"]),
        on_tiny_step("tiny step: validate", &["validate", "s.toml", "--backend", "cpu"]),
        case("range spanning more than the largest double", "[kinematics]\ndeviation_phase_deg = { from = -1.7e308, to = 1.7e308, steps = 3 }\n", &["s.toml:2:23", "kinematics.deviation_phase_deg", "from -170000", "spans more than the largest number"]),
        case("stepped range spanning more than the largest double", "[kinematics]\ndeviation_phase_deg = { from = -1.7e308, to = 1.7e308, step = 1e307 }\n", &["s.toml:2:23", "spans more than the largest number"]),
        case("subnormal frequency", "[kinematics]\nfrequency_hz = 5e-324\n", &["s.toml:2:16", "kinematics.frequency_hz = 5e-324", "must be > 0 Hz and a normal number (at least 2.2250738585072014e-308"]),
        case("non-ASCII key", "[kinematics]\nα_mid_deg = 30\n", &["s.toml:2:1", "malformed TOML", "`α` is not ASCII", "A–Z"]),
        case("swept parameter the family ignores", "[kinematics]\nalpha_mid_deg = [20, 40, 60]\n", &["s.toml:2:17", "kinematics.alpha_mid_deg is swept, but family \"sinusoid\" does not read it", "\"berman-wang\", \"sane-dickinson\""]),
        case("swept parameter no swept family reads", "[kinematics]\nfamily = [\"sinusoid\", \"berman-wang\"]\nrotation_duration = [0.1, 0.2]\n", &["s.toml:3:21", "kinematics.rotation_duration is swept, but family \"sinusoid\", \"berman-wang\" does not read it", "\"sane-dickinson\""]),
        Case {
            name: "10,000 nested parentheses in --keep",
            spec: Some(BASE),
            args: reduce(vec!["--keep".into(), format!("{} > 1", deep(10_000))]),
            setup: nothing,
            expect: vec!["--keep", "nested deeper than 256 levels", "column 257"],
        },
        Case {
            name: "10,000 nested parentheses in --by",
            spec: Some(BASE),
            args: reduce(vec!["--top".into(), "3".into(), "--by".into(), deep(10_000)]),
            setup: nothing,
            expect: vec!["--by", "nested deeper than 256 levels"],
        },
        Case {
            name: "10,000 nested parentheses in --pareto",
            spec: Some(BASE),
            args: reduce(vec!["--pareto".into(), format!("max:{},min:power_mean", deep(10_000))]),
            setup: nothing,
            expect: vec!["--pareto", "nested deeper than 256 levels"],
        },
        Case {
            name: "10,000 nested parentheses in [output] keep",
            spec: Some(leak(format!("{BASE}[output]\nkeep = \"{} > 1\"\n", deep(10_000)))),
            args: args(&["sweep", "s.toml", "--backend", "cpu", "-q"]),
            setup: nothing,
            expect: vec!["keep", "nested deeper than 256 levels"],
        },
        Case {
            name: "--by without --top",
            spec: Some(BASE),
            args: reduce(vec!["--by".into(), "lift_mean".into(), "--out".into(), "r".into()]),
            setup: nothing,
            expect: vec!["--by ranks rows for --top K: give --top too"],
        },
        Case {
            name: "--by without --top, into a map",
            spec: Some(BASE),
            args: sweep(&["--by", "lift_mean"]),
            setup: nothing,
            expect: vec!["--by ranks rows for --top K: give --top too"],
        },
        Case {
            name: "merge a shard that has not run",
            spec: None,
            args: args(&["merge", "--out", "o.npy", "o.shard-0-of-2.npy", "o.shard-1-of-2.npy"]),
            setup: nothing,
            expect: vec!["o.shard-0-of-2.npy: no such shard output", "has not run"],
        },
        Case {
            name: "merge a shard that has not finished",
            spec: None,
            args: args(&["merge", "--out", "o.npy", "o.shard-0-of-2.npy", "o.shard-1-of-2.npy"]),
            setup: |d| std::fs::write(d.join(".o.shard-0-of-2.npy.partial"), b"\x93NUMPY").unwrap(),
            expect: vec!["o.shard-0-of-2.npy: the shard has not finished", ".o.shard-0-of-2.npy.partial", "--resume"],
        },
        Case {
            name: "--resume with a manifest that is not UTF-8",
            spec: Some(BASE),
            args: sweep(&["--resume"]),
            setup: |d| std::fs::write(d.join(".o.npy.manifest.json"), b"{\"rows\": \xff\xfe}").unwrap(),
            expect: vec!["--resume", ".o.npy.manifest.json is damaged", "delete it to start over"],
        },
        Case {
            name: "validate --sample 0",
            spec: Some(BASE),
            args: args(&["validate", "s.toml", "--sample", "0", "--backend", "cpu"]),
            setup: nothing,
            expect: vec!["--sample 0 is out of range", "≥ 1"],
        },
        Case {
            name: "slurm --tasks beyond SLURM's ceiling",
            spec: Some(BASE),
            args: args(&["slurm", "s.toml", "--tasks", "10000000", "--out", "o.npy"]),
            setup: nothing,
            expect: vec!["--tasks 10000000 is out of range", "at most 4000000 tasks"],
        },
        Case {
            name: "slurm --tasks beyond the combinations",
            spec: Some(BASE),
            args: args(&["slurm", "s.toml", "--tasks", "4", "--out", "o.npy"]),
            setup: nothing,
            expect: vec!["--tasks 4 is more than the spec's 1 combinations"],
        },
        Case {
            name: "slurm --tasks beyond the merge job's command line",
            spec: Some("[kinematics]\nstroke_amplitude_deg = { from = 10, to = 100, steps = 10000 }\nrotation_amplitude_deg = { from = 10, to = 80, steps = 10000 }\n"),
            args: args(&["slurm", "s.toml", "--tasks", "50000", "--out", "o.npy"]),
            setup: nothing,
            expect: vec!["--tasks 50000", "bytes of shard names", "use fewer tasks"],
        },
        Case {
            name: "newline in slurm --partition",
            spec: Some(BASE),
            args: args(&["slurm", "s.toml", "--tasks", "1", "--out", "o.npy", "--partition", "cpu\n#SBATCH --mem=1T"]),
            setup: nothing,
            expect: vec!["--partition", "'\\n' is not allowed in a #SBATCH line", "partition names"],
        },
        Case {
            name: "space in slurm --time",
            spec: Some(BASE),
            args: args(&["slurm", "s.toml", "--tasks", "1", "--out", "o.npy", "--time", "1:00 --mem=1T"]),
            setup: nothing,
            expect: vec!["--time", "' ' is not allowed", "2:00:00"],
        },
        Case {
            name: "fit of forces that overflow",
            spec: Some(BASE),
            args: args(&["fit", "s.toml", "--forces", "f.csv", "--free", "rotational_coefficient"]),
            setup: |d| overflowing_forces(d),
            expect: vec!["f.csv", "the fit overflows", "1e308 N"],
        },
        Case {
            name: "fit --window NaN",
            spec: Some(BASE),
            args: args(&["fit", "s.toml", "--forces", "f.csv", "--window", "nan,1", "--free", "rotational_coefficient"]),
            setup: |d| overflowing_forces(d),
            expect: vec!["--window NaN,1", "must be finite numbers"],
        },
    ]);
    // `flapsweep trim`: a name no expression knows, a constraint on nothing free, no free
    // parameter, a free parameter with from = to, an axis of options, a constraint without a
    // relation.
    const TRIM: &str = "[kinematics]\nfamily = \"sinusoid\"\nstroke_amplitude_deg = { from = 100, to = 160, steps = 2 }\n[resolution]\ntime_samples = 8\nblade_elements = 4\n";
    let trim = |name: &'static str, spec: &'static str, extra: &[&str], expect: &[&'static str]| {
        let mut a = args(&[
            "trim",
            "s.toml",
            "--backend",
            "cpu",
            "--global",
            "64",
            "--out",
            "t.csv",
        ]);
        if !extra.contains(&"--minimize") {
            a.extend(args(&["--minimize", "power_mean"]));
        }
        a.extend(extra.iter().map(|s| s.to_string()));
        Case {
            name,
            spec: Some(spec),
            args: a,
            setup: nothing,
            expect: expect.to_vec(),
        }
    };
    v.extend([
        trim("trim: unknown name", TRIM, &["--require", "vertical_forse_mean = 1e-5"], &["--require", "unknown name `vertical_forse_mean` at column 1", "vertical_force_mean"]),
        trim("trim: unknown name in the objective", TRIM, &["--minimize", "powr_mean"], &["--minimize", "unknown name `powr_mean`", "power_mean"]),
        trim("trim: constraint on a fixed parameter", TRIM, &["--require", "frequency_hz <= 200"], &["\"frequency_hz <= 200\"", "no output and no free parameter", "frequency_hz is not free", "stroke_amplitude_deg"]),
        trim("trim: no free parameters", BASE, &[], &["s.toml sweeps no parameter", "free parameters are the spec's swept axes"]),
        trim("trim: from = to", "[kinematics]\nstroke_amplitude_deg = { from = 120, to = 120, steps = 2 }\n", &[], &["kinematics.stroke_amplitude_deg", "from = to = 120", "from < to"]),
        trim("trim: an axis of options", "[kinematics]\nstroke_amplitude_deg = { from = 100, to = 160, steps = 2 }\n[model]\ntranslational = [\"wang2004\", \"dickinson1999\"]\n", &[], &["model.translational is swept over options", "real numbers"]),
        trim("trim: a constraint without a relation", TRIM, &["--require", "vertical_force_mean"], &["--require \"vertical_force_mean\"", "needs a relation", "EXPR = VALUE"]),
        trim("trim: --over a free parameter", TRIM, &["--over", "stroke_amplitude_deg=100:150:3"], &["--over stroke_amplitude_deg=100:150:3", "is a free parameter"]),
    ]);
    v
}

/// A forces file `f.csv` of 1e308 N: finite numbers whose squares overflow.
fn overflowing_forces(d: &Path) {
    let mut t = String::from("t_s,fx_N,fy_N,fz_N\n");
    for i in 0..40 {
        let s = if i % 2 == 0 { "" } else { "-" };
        t.push_str(&format!("{},{s}1e308,0,{s}1e308\n", i as f64 * 0.01));
    }
    std::fs::write(d.join("f.csv"), t).unwrap();
}

/// Files a failed run must not have made outside its folder.
const OUTSIDE: &[&str] = &[
    "/dev/full.json",
    "/dev/.full.partial",
    "/dev/.full.manifest.json",
    "/dev/.full.json.partial",
    "/proc/flapsweep-o.npy",
    "/proc/.flapsweep-o.npy.partial",
];

#[test]
fn every_bad_input_gets_one_clear_message_and_leaves_nothing() {
    let mut table = Vec::new();
    let mut failures = Vec::new();
    for c in cases() {
        let dir = TempDir::new("bad");
        if let Some(s) = c.spec {
            std::fs::write(dir.join("s.toml"), s).unwrap();
        }
        (c.setup)(dir.path());
        let before = dir.listing();
        let contents: Vec<(String, Option<Vec<u8>>)> = before
            .iter()
            .filter(|f| !f.ends_with('/'))
            .map(|f| (f.clone(), std::fs::read(dir.join(f)).ok()))
            .collect();
        let a: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let o = run_in(dir.path(), &a, &[]);
        let err = stderr(&o);
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        let mut why = Vec::new();
        if o.status.code() != Some(1) {
            why.push(format!("exit status {:?}, expected 1", o.status.code()));
        }
        if lines.len() != 1 || !lines[0].starts_with("error: ") {
            why.push(format!("expected one `error: …` line, got {lines:?}"));
        }
        if !o.stdout.is_empty() {
            why.push(format!(
                "stdout not empty: {}",
                String::from_utf8_lossy(&o.stdout)
            ));
        }
        for e in &c.expect {
            if !err.contains(e) {
                why.push(format!("message lacks {e:?}"));
            }
        }
        let after = dir.listing();
        if after != before {
            why.push(format!("files changed: before {before:?}, after {after:?}"));
        }
        for (f, content) in &contents {
            if std::fs::read(dir.join(f)).ok() != *content {
                why.push(format!("{f} was changed"));
            }
        }
        for f in OUTSIDE {
            if Path::new(f).exists() {
                why.push(format!("{f} was created"));
            }
        }
        let shown = err.trim().trim_start_matches("error: ").replace('|', "\\|");
        table.push(format!("| {} | {} |", c.name, shown.replace('\n', " ⏎ ")));
        if !why.is_empty() {
            failures.push(format!(
                "{}: {}\n    message: {err}",
                c.name,
                why.join("; ")
            ));
        }
    }
    println!("\n| case | message (after `error: `) |\n|---|---|");
    for row in &table {
        println!("{row}");
    }
    println!("\n{} cases", table.len());
    assert!(
        failures.is_empty(),
        "{} of {} bad-input cases fall short:\n{}",
        failures.len(),
        table.len(),
        failures.join("\n")
    );
}

/// `--top K` far beyond the rows a sweep has (it once allocated room for K rows up front: 48 GB
/// for `--top 1000000000`, an abort) ranks every row.
#[test]
fn a_top_larger_than_the_sweep_ranks_every_row() {
    let dir = TempDir::new("top");
    std::fs::write(
        dir.join("s.toml"),
        "[kinematics]\nstroke_amplitude_deg = { from = 100, to = 160, steps = 20 }\nrotation_amplitude_deg = { from = 20, to = 70, steps = 20 }\n[resolution]\ntime_samples = 8\nblade_elements = 4\n",
    )
    .unwrap();
    let o = run_in(
        dir.path(),
        &[
            "sweep",
            "s.toml",
            "--backend",
            "cpu",
            "-q",
            "--top",
            "1000000000",
            "--by",
            "lift_mean",
            "--out",
            "r",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let top = std::fs::read_to_string(dir.join("r/top.csv")).unwrap();
    assert_eq!(
        top.lines().count(),
        1 + 400,
        "{}",
        &top[..top.len().min(400)]
    );
}

/// Rows whose objective is not finite are left out of `--top` and `--pareto`, and the sweep
/// says how many (they were dropped without a word).
#[test]
fn rows_with_a_non_finite_objective_are_counted() {
    let dir = TempDir::new("nonfinite");
    std::fs::write(
        dir.join("s.toml"),
        "[kinematics]\nstroke_amplitude_deg = [100, 120, 140]\n[resolution]\ntime_samples = 8\nblade_elements = 4\n",
    )
    .unwrap();
    // Finite on the row of 100°, NaN (the root of a negative number) on the other two.
    let by = "sqrt(100 - stroke_amplitude_deg) + lift_mean";
    let o = run_in(
        dir.path(),
        &[
            "sweep",
            "s.toml",
            "--backend",
            "cpu",
            "--top",
            "5",
            "--by",
            by,
            "--pareto",
            &format!("max:{by},min:power_mean"),
            "--out",
            "r",
        ],
        &[],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(&format!(
            "2 valid rows not ranked by --top (--by {by} is not finite there)"
        )),
        "{err}"
    );
    assert!(
        err.contains(
            "1 on the Pareto front (2 valid rows left off: an objective is not finite there)"
        ),
        "{err}"
    );
    let top = std::fs::read_to_string(dir.join("r/top.csv")).unwrap();
    assert_eq!(top.lines().count(), 2, "{top}");
}
