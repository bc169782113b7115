"""The Python package's benchmarks, side by side in one run, medians; writes
results/BENCHMARKS-python.md.

    pip install ./python          # a release wheel (what users get); or maturin develop --release
    python python/bench.py > results/BENCHMARKS-python.md

- The hover map (examples/hover-map.toml, 1,370,250 rows) on `backend="cpu"`: `flapsweep.sweep`
  into memory against the command line's `sweep --backend cpu --out /dev/null -q`, the CLI run
  in-process through the package's entry point (`_flapsweep.main`: the binary's `main`, from the
  same build, without a process start), interleaved.
- Peak memory a sweep adds: peak RSS (VmHWM) less the RSS after `import flapsweep, xarray`, in a
  fresh process, against the map's array size.
- `flapsweep.fit` on 200 samples with 6 free coefficients, and `flapsweep.trace` of one
  wingbeat (128 samples × 16 elements), each also without the xarray/pandas wrapping.
"""

from __future__ import annotations

import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import flapsweep as fs
from flapsweep import _flapsweep

REPO = Path(__file__).resolve().parents[1]
HOVER = REPO / "examples" / "hover-map.toml"

FIT_SPEC = """\
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "sane-dickinson"
frequency_hz = 0.168
stroke_amplitude_deg = 160
alpha_mid_deg = 40
rotation_phase = 0.1
[model]
translational = "dickinson-form"
rotational = "constant"
rotational_coefficient = 1.55
added_mass = true
axis = 0.25
[resolution]
time_samples = 200
blade_elements = 16
"""

TRACE_SPEC = FIT_SPEC.replace("time_samples = 200", "time_samples = 128")


def median_time(f, repeat: int) -> tuple[float, float, float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), max(times)


def rss_child() -> str:
    """A fresh process: RSS after the imports, peak after the in-memory hover sweep, array."""
    code = f"""
import flapsweep, xarray
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
before = status("VmRSS")
ds = flapsweep.sweep({str(HOVER)!r}, backend="cpu")
peak = status("VmHWM")
import numpy
root = ds["lift_mean"].values
while isinstance(root.base, numpy.ndarray):
    root = root.base
print(before, peak, root.nbytes, ds["valid"].values.nbytes)
"""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout


def main() -> None:
    reps = int(os.environ.get("FLAPSWEEP_BENCH_REPEAT", "5"))
    spec = fs.Spec.load(HOVER)
    fs.sweep(spec, backend="cpu")  # warm: the adapter list, the page cache
    py, cli = [], []
    argv = ["flapsweep", "sweep", str(HOVER), "--backend", "cpu", "--out", "/dev/null", "--force",
            "-q"]
    for _ in range(reps):
        t0 = time.perf_counter()
        ds = fs.sweep(spec, backend="cpu")
        py.append(time.perf_counter() - t0)
        del ds
        t0 = time.perf_counter()
        assert _flapsweep.main(argv) == 0
        cli.append(time.perf_counter() - t0)
    before, peak, array, valid = map(int, rss_child().split())

    fit_spec = fs.Spec.from_toml(FIT_SPEC)
    truth = fit_spec.with_(lift_coefficients=[0.3, 1.5], drag_coefficients=[1.8, -1.4],
                           rotational_coefficient=1.7, added_mass_scale=1.1)
    tr = fs.trace(truth)
    forces = (tr["t"].values, tr["force_x"].values, tr["force_y"].values, tr["force_z"].values)
    free = ["lift_coefficients", "drag_coefficients", "rotational_coefficient",
            "added_mass_scale"]
    fitted = fs.fit(fit_spec, forces, free=free)
    assert len(fitted.report["covariance"]["order"]) == 6 and fitted.n_samples == 200
    t, f = forces[0], np.stack(forces[1:], axis=1)
    n_fit = 200
    fit_full = median_time(lambda: fs.fit(fit_spec, forces, free=free), n_fit)
    fit_core = median_time(lambda: _flapsweep.fit_forces(fit_spec._inner, t, f, ",".join(free)),
                           n_fit)
    trace_spec = fs.Spec.from_toml(TRACE_SPEC)
    n_trace = 500
    trace_full = median_time(lambda: fs.trace(trace_spec), n_trace)
    trace_core = median_time(lambda: _flapsweep.trace(trace_spec._inner), n_trace)

    ms = lambda s: f"{s[0] * 1e3:.3f} ms ({s[1] * 1e3:.3f}–{s[2] * 1e3:.3f})"  # noqa: E731
    med_py, med_cli = statistics.median(py), statistics.median(cli)
    added = peak - before
    print("# Benchmarks of the Python package\n")
    print("Regenerate with `python python/bench.py > results/BENCHMARKS-python.md` (a release "
          "build of the package: `pip install ./python`). The machine is shared and noisy: "
          "the ratios, measured side by side in one run, are what count.\n")
    print("## Machine\n")
    print(f"- {platform.processor() or platform.machine()}, {os.cpu_count()} logical cores; "
          f"Python {platform.python_version()}, NumPy {np.__version__}")
    print(f"- flapsweep {fs.__version__}; {reps} interleaved repetitions of each sweep\n")
    print("## The hover map in memory (examples/hover-map.toml, 1,370,250 rows, `backend=\"cpu\"`)\n")
    print("| what | median wall time (min–max) |")
    print("|---|---|")
    print(f"| `flapsweep.sweep(spec, backend=\"cpu\")` → Dataset | {med_py:.3f} s "
          f"({min(py):.3f}–{max(py):.3f}) |")
    print(f"| CLI `sweep --backend cpu --out /dev/null --force -q` (its `main`, in-process) | "
          f"{med_cli:.3f} s ({min(cli):.3f}–{max(cli):.3f}) |")
    print(f"| ratio Python / CLI | {med_py / med_cli:.3f} (target ≤ 1.10) |\n")
    print("| memory | bytes |")
    print("|---|---|")
    print(f"| the map's array (rows × columns, f32) | {array:,} |")
    print(f"| `valid` as booleans (the one other array) | {valid:,} |")
    print(f"| peak RSS added by the call (VmHWM − RSS after the imports) | {added:,} |")
    print(f"| ratio added / array | {added / array:.3f} (target ≤ 1.3) |\n")
    print("## Small calls (medians of "
          f"{n_fit} fits, {n_trace} traces; min–max)\n")
    print("| call | the package's function | the extension's call alone (NumPy arrays, JSON) "
          "| target |")
    print("|---|---|---|---|")
    print(f"| `flapsweep.fit`: 200 samples, 6 free coefficients (its `.spec` and `.traces` are "
          f"made when first read) | {ms(fit_full)} | "
          f"{ms(fit_core)} | ≤ 2 ms |")
    print(f"| `flapsweep.trace`: 128 samples × 16 elements, to an xarray Dataset | "
          f"{ms(trace_full)} | "
          f"{ms(trace_core)} | ≤ 1 ms |")


if __name__ == "__main__":
    main()
