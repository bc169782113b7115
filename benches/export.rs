//! The exported C's cost per call: `NAME_eval` of a 4-D map with 3 quantities, with and without
//! the Jacobian, for the f32, f16 and i16 tables and the degree-2 and degree-3 surrogates,
//! compiled by the system C compiler at -O2 into a timing harness (2·10⁵ calls at points
//! spread over the box, the median of 15 repeats, timed by `clock_gettime` of the process's
//! CPU time: on a shared machine the wall clock also counts the time the harness waits for a
//! core). Then the operations one
//! table call makes, counted from the loop structure of the generated C, and what they cost on
//! a Cortex-M4F. Run: `cargo bench --bench export` (the Rust side only generates the C, so
//! `--profile dev` measures the same).

use flapsweep::export::c::{self, Dtype};
use flapsweep::export::surrogate::Surrogate;
use flapsweep::export::{Provenance, Selection, Source};
use std::path::Path;
use std::process::Command;

/// A 4-D grid: 8 × 8 × 6 (log) × 6 nodes, the coefficient set fixed.
const SPEC: &str = r#"
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = { from = 0.1, to = 0.4, steps = 6, spacing = "log" }
stroke_amplitude_deg = { from = 60, to = 180, steps = 8 }
alpha_mid_deg = { from = 10, to = 80, steps = 8 }
rotation_phase = { from = -0.25, to = 0.25, steps = 6 }
[model]
translational = "dickinson1999"
rotational = "theory"
added_mass = true
[resolution]
time_samples = 32
blade_elements = 8
"#;

const CALLS: usize = 200_000;
const REPEATS: usize = 15;

/// The timing harness: points spread over the box by a fixed generator, then REPEATS timings
/// of CALLS calls; prints the median ns per call with and without the Jacobian.
fn harness(name: &str) -> String {
    let p = name.to_ascii_uppercase();
    format!(
        r#"#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{name}.h"
#define POINTS 4096
static float lo[{p}_DIMS], hi[{p}_DIMS];
static double now(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}}
static int compare(const void *a, const void *b)
{{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}}
int main(int argc, char **argv)
{{
    static float x[POINTS][{p}_DIMS];
    float out[{p}_QUANTITIES], jac[{p}_QUANTITIES][{p}_DIMS];
    double times[2][{repeats}], sink = 0.0;
    unsigned long s = 12345;
    int i, k, r, with;
    if (argc != 1 + 2 * {p}_DIMS) {{
        return 2;
    }}
    for (k = 0; k < {p}_DIMS; k++) {{
        lo[k] = (float)atof(argv[1 + 2 * k]);
        hi[k] = (float)atof(argv[2 + 2 * k]);
    }}
    for (i = 0; i < POINTS; i++) {{
        for (k = 0; k < {p}_DIMS; k++) {{
            s = s * 6364136223846793005UL + 1442695040888963407UL;
            x[i][k] = lo[k] + (hi[k] - lo[k]) * (float)((s >> 40) & 0xffffff) / 16777216.0f;
        }}
    }}
    for (r = 0; r < {repeats}; r++) {{
        for (with = 0; with < 2; with++) {{
            double t0 = now();
            for (i = 0; i < {calls}; i++) {{
                {name}_eval(x[i % POINTS], out, with ? jac : NULL);
                sink += out[0];
            }}
            times[with][r] = (now() - t0) / {calls};
            sink += jac[0][0];
        }}
    }}
    qsort(times[0], {repeats}, sizeof(double), compare);
    qsort(times[1], {repeats}, sizeof(double), compare);
    printf("%.1f %.1f %g\n", times[1][{repeats} / 2], times[0][{repeats} / 2], sink);
    return 0;
}}
"#,
        calls = CALLS,
        repeats = REPEATS
    )
}

/// Compiles the files with the harness at -O2 and runs it: (ns with, ns without the Jacobian).
fn time(dir: &Path, name: &str, header: &str, source: &str, sel: &Selection) -> (f64, f64) {
    std::fs::write(dir.join(format!("{name}.h")), header).unwrap();
    std::fs::write(dir.join(format!("{name}.c")), source).unwrap();
    std::fs::write(dir.join(format!("{name}_bench.c")), harness(name)).unwrap();
    let exe = dir.join(format!("{name}_bench"));
    let st = Command::new("cc")
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
        ])
        .arg(dir.join(format!("{name}_bench.c")))
        .arg(dir.join(format!("{name}.c")))
        .arg("-o")
        .arg(&exe)
        .arg("-lm")
        .status()
        .expect("cc runs");
    assert!(st.success());
    let bounds: Vec<String> = sel
        .axes
        .iter()
        .flat_map(|a| [a.lo().to_string(), a.hi().to_string()])
        .collect();
    let o = Command::new(&exe).args(&bounds).output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    (v[0], v[1])
}

/// The operations of one f32 table call with the Jacobian, counted from the generated C's
/// code (D axes, L of them log, Q quantities, C = 2^D corners). Per axis (`NAME_locate`): 7
/// float compares (the clamp, the even-spacing flag, the two adjusting loops' bounds, t's
/// clamp) and as many integer ones, the cell's guess (u − c_0)·(1/step) and t = (u − c_i)·(1/w)
/// (4 flops), floorf, on a log axis logf and dt/dx = (1/w)/x (a division), about 10 loads. The
/// gather: C offsets and C·Q elements loaded. The reduction: per quantity, C − 1 lerps
/// a + t·(b − a) (3 flops) for the values, C − 1 subtractions for the new slopes, and
/// Σ_k k·C/2^(k+1) lerps for the slopes carried, each value read twice and written once; the
/// end: Q·D multiplications.
struct Ops {
    flops: usize,
    compares: usize,
    divisions: usize,
    floorf: usize,
    logf: usize,
    memory: usize,
}

fn count_ops(d: usize, logs: usize, q: usize) -> Ops {
    let c = 1usize << d;
    let carried: usize = (0..d).map(|k| k * (c >> (k + 1))).sum();
    let lerps = q * (c - 1 + carried);
    Ops {
        flops: 4 * d + 3 * lerps + q * (c - 1) + q * d,
        compares: 14 * d,
        divisions: logs,
        floorf: d,
        logf: logs,
        memory: 10 * d + c + c * q + 3 * (lerps + q * (c - 1)) + q * (d + 1),
    }
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("map.toml"), SPEC).unwrap();
    let spec = flapsweep::Spec::load(&dir.path().join("map.toml")).unwrap();
    let out = dir.path().join("map.npy");
    let cpu = flapsweep::BackendChoice::new(flapsweep::BackendKind::Cpu, None);
    flapsweep::Plan::sweep(flapsweep::SweepRequest::new(spec, out.clone(), cpu))
        .map_err(flapsweep::Error::from)
        .and_then(|p| p.open_and_run())
        .unwrap();
    let src = Source::load(&out).unwrap();
    let quantities: Vec<String> = ["lift_mean", "thrust_mean", "power_mean"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let sel = Selection::new(&src.map, &quantities, None, &[]).unwrap();
    let prov = Provenance::of(&src, "cargo bench --bench export");
    let cc = Command::new("cc").arg("--version").output().unwrap();
    println!(
        "{}-D map ({} nodes), {} quantities; {}; -O2, median of {REPEATS} × {CALLS} calls",
        sel.axes.len(),
        sel.nodes(),
        sel.quantities.len(),
        String::from_utf8_lossy(&cc.stdout)
            .lines()
            .next()
            .unwrap_or("cc")
    );
    println!("{:<22} {:>16} {:>16}", "", "with Jacobian", "values only");
    for dtype in [Dtype::F32, Dtype::F16, Dtype::I16] {
        let name = format!("map_{}", dtype.name());
        let g = c::generate(&sel, dtype, &name, &prov).unwrap();
        let (with, without) = time(dir.path(), &name, &g.header, &g.source, &sel);
        println!(
            "{:<22} {with:>13.1} ns {without:>13.1} ns",
            format!("table {}", dtype.name())
        );
    }
    for degree in [2, 3] {
        let s = Surrogate::fit(&src, &sel, degree).unwrap();
        let name = format!("fit{degree}");
        let (h, cfile) = s.c_files(&name, &sel, &prov);
        let (with, without) = time(dir.path(), &name, &h, &cfile, &sel);
        println!(
            "{:<22} {with:>13.1} ns {without:>13.1} ns",
            format!("surrogate degree {degree} ({} terms)", s.exponents.len())
        );
        let held: Vec<String> = s
            .held_out_errors
            .iter()
            .zip(&s.magnitude)
            .map(|(e, m)| format!("{:.1e}", e.max / m))
            .collect();
        println!(
            "    its max error at the {} held-out cell centres, of each quantity's max |value|: {}",
            s.held_out_points,
            held.join(", ")
        );
    }
    let logs = sel.axes.iter().filter(|a| a.log).count();
    let ops = count_ops(sel.axes.len(), logs, sel.quantities.len());
    // Cortex-M4F: single-cycle FPU add, multiply and compare, VDIV.F32 14 cycles, a load or
    // store 2 cycles (zero-wait memory); floorf and logf from a typical embedded libm taken as
    // 20 and 100 cycles.
    let cycles = ops.flops
        + ops.compares
        + 14 * ops.divisions
        + 20 * ops.floorf
        + 100 * ops.logf
        + 2 * ops.memory;
    println!(
        "table f32 call with the Jacobian, counted: {} flops, {} compares, {} divisions, {} floorf, {} logf, {} loads and stores",
        ops.flops, ops.compares, ops.divisions, ops.floorf, ops.logf, ops.memory
    );
    println!(
        "Cortex-M4F estimate: about {cycles} cycles = {:.1} µs at 168 MHz ({:.1}% of a 5 kHz cycle)",
        cycles as f64 / 168.0,
        100.0 * cycles as f64 / 168.0 / 200.0
    );
}
