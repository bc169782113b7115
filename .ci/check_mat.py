#!/usr/bin/env python3
"""A MAT file written by `flapsweep table export --format mat`, read by scipy.io.loadmat.

Usage: check_mat.py FLAPSWEEP_BINARY

Sweeps one small grid spec (a log-spaced axis among its three) to NPY on the CPU path, exports
every quantity to MAT, and checks with scipy.io.loadmat and numpy (reading the NPY and its JSON
sidecar itself): one vector per axis holding its nodes, every quantity an array over the axes
(in their order) equal element for element to the NPY's column, `axes` naming them in order,
`log_axes`, `units` for every axis and quantity, and `spec` the sidecar's text. Then a slice
(`--axes` with `--at` at nodes) equals the NPY's sub-array, and interpolating the file as
examples/matlab/use_map.m does with interpn (linear, log axes given as log(nodes)), here with
scipy's RegularGridInterpolator, gives `flapsweep table query` at points between nodes. Exits non-zero on the first failed
check; the last line counts the checks.
"""

import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import scipy.interpolate
import scipy.io

SPEC = """[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = { from = 0.1, to = 0.4, steps = 3, spacing = "log" }
stroke_amplitude_deg = { from = 60, to = 180, steps = 7 }
alpha_mid_deg = { from = 10, to = 80, steps = 5 }
[model]
translational = "dickinson1999"
rotational = "theory"
added_mass = true
[resolution]
time_samples = 16
blade_elements = 4
"""

passed = 0


def check(ok, what):
    global passed
    if not ok:
        print(f"check_mat: FAILED: {what}", file=sys.stderr)
        print(f"{passed} passed, 1 failed")
        sys.exit(1)
    passed += 1


def text(v):
    """A MAT char row as loadmat gives it (an array holding one string)."""
    return str(np.atleast_1d(v)[0]) if np.size(v) else ""


def main():
    binary = pathlib.Path(sys.argv[1]).resolve()
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        (d / "s.toml").write_text(SPEC)
        run = lambda *a: subprocess.run([binary, *a], cwd=d, check=True, stdout=subprocess.DEVNULL)
        run("sweep", "s.toml", "--out", "map.npy", "--backend", "cpu", "-q")
        run("table", "export", "map.npy", "--format", "mat", "--out", "map.mat")
        side = json.loads((d / "map.json").read_text())
        table = np.load(d / "map.npy").astype(np.float64)
        axes = [a["name"] for a in side["axes"]]
        shape = tuple(len(a["values"]) for a in side["axes"])
        columns = [c["name"] for c in side["columns"]]
        m = scipy.io.loadmat(d / "map.mat")
        for a in side["axes"]:
            v = m[a["name"]]
            check(v.shape == (len(a["values"]), 1), f"{a['name']} shape {v.shape}")
            check(np.array_equal(v[:, 0], np.array(a["values"])), f"{a['name']} nodes")
        names = [text(c) for c in m["axes"][0]]
        check(names == axes, f"axes {names} != {axes}")
        logs = [bool(a["log"]) for a in side["axes"]]
        check([bool(x) for x in m["log_axes"][0]] == logs, f"log_axes {m['log_axes']}")
        check(any(logs), "the spec has a log axis")
        units = m["units"][0, 0]
        for q in side["quantities"]:
            v = m[q["name"]]
            want = table[:, columns.index(q["name"])].reshape(shape)
            check(v.shape == shape, f"{q['name']} shape {v.shape} != {shape}")
            check(np.array_equal(v, want), f"{q['name']} values != NPY")
            check(text(units[q["name"]]) == q["unit"], f"{q['name']} unit")
        for a in side["axes"]:
            check(text(units[a["name"]]) == a["unit"], f"{a['name']} unit")
        check(text(m["spec"]) == side["spec"], "spec text")
        check(text(m["fixed"]) == "none", f"fixed {m['fixed']}")
        check("table export" in text(m["command"]), f"command {m['command']}")

        # The interpolation of examples/matlab/use_map.m (interpn, log axes in log) is the one
        # of `table query`.
        grid = [np.log(m[n][:, 0]) if lg else m[n][:, 0] for n, lg in zip(axes, logs)]
        rng = np.random.default_rng(3)
        for _ in range(5):
            x = [a["values"][0] + (a["values"][-1] - a["values"][0]) * rng.uniform(0.05, 0.95)
                 for a in side["axes"]]
            at = ",".join(f"{n}={v!r}" for n, v in zip(axes, x))
            q = subprocess.run([binary, "table", "query", "map.npy", "--at", at, "--json"],
                               cwd=d, check=True, capture_output=True, text=True)
            want = json.loads(q.stdout)["lift_mean"]
            point = [np.log(v) if lg else v for v, lg in zip(x, logs)]
            got = scipy.interpolate.RegularGridInterpolator(grid, m["lift_mean"])(point)[0]
            check(abs(got - want) <= 1e-12 * abs(want), f"interpn-like {got} != table query {want} at {at}")

        # A slice at nodes: the sub-array of the NPY.
        f = side["axes"][0]["values"][1]
        run("table", "export", "map.npy", "--format", "mat", "--quantities", "lift_mean",
            "--axes", "alpha_mid_deg,stroke_amplitude_deg", "--at", f"frequency_hz={f}",
            "--out", "slice")
        s = scipy.io.loadmat(d / "slice.mat")
        want = table[:, columns.index("lift_mean")].reshape(shape)[1, :, :]
        check(s["lift_mean"].shape == want.shape, f"slice shape {s['lift_mean'].shape}")
        check(np.array_equal(s["lift_mean"], want), "slice values != NPY")
        check(text(s["fixed"]) == f"frequency_hz={f}", f"slice fixed {s['fixed']}")
    print(f"check_mat: {passed} passed, 0 failed")


main()
