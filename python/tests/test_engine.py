"""The API against the command line's files, bit for bit: trace, sweep (memory, NPY, Zarr,
samples, reductions), fit, force maps, validate, sensitivity, wing."""

import json

import numpy as np
import pandas as pd
import pytest

import flapsweep as fs
from conftest import EXAMPLES, cli_error, run_cli


def test_wing_is_the_cli_json():
    got = fs.wing("robofly")
    assert got == json.loads(run_cli("wing", "--preset", "robofly", "--json").stdout)
    assert got["name"] == "robofly" and got["area_m2"] > 0
    with pytest.raises(fs.RequestError, match="unknown|preset"):
        fs.wing("nosuchwing")


def test_trace_equals_the_cli_csv(tmp_path):
    spec = EXAMPLES / "trace-robofly.toml"
    run_cli("trace", spec, "--out", tmp_path / "t.csv")
    want = pd.read_csv(tmp_path / "t.csv")
    ds = fs.trace(spec)
    got = ds.to_pandas().reset_index()
    assert len(got) == len(want) == 200
    # The CSV's header names each column with its unit: `name (unit)` or `name_unit`.
    for i, col in enumerate(want.columns):
        np.testing.assert_array_equal(got.iloc[:, i].to_numpy(), want[col].to_numpy(), err_msg=col)
    side = json.loads((tmp_path / "t.json").read_text())
    for q in side["stroke_averages"]:
        assert ds.attrs["stroke_averages"][q["name"]] == q["value"]
    assert ds["t"].attrs["units"] == "s"


def test_trace_of_a_sweep_needs_an_index(small):
    with pytest.raises(fs.RequestError) as e:
        fs.trace(small)
    assert str(e.value) == cli_error("trace", small, "--out", small.with_suffix(".csv"))
    one = fs.trace(small, index=7)
    assert one.sizes["t"] == 32


@pytest.mark.parametrize("backend", ["cpu", "reference"])
def test_sweep_in_memory_equals_the_npy(small, tmp_path, backend):
    run_cli("sweep", small, "--backend", backend, "--out", tmp_path / "m.npy", "-q")
    rows = np.load(tmp_path / "m.npy")
    side = json.loads((tmp_path / "m.json").read_text())
    names = [c["name"] for c in side["columns"]]
    ds = fs.sweep(small, backend=backend)
    assert dict(ds.sizes) == {"stroke_amplitude_deg": 3, "alpha_mid_deg": 4, "axis": 5}
    assert ds["lift_mean"].dtype == rows.dtype
    for j, name in enumerate(names[3:], start=3):
        got = ds[name].values.ravel()
        want = rows[:, j] != 0 if name == "valid" else rows[:, j]
        np.testing.assert_array_equal(got, want, err_msg=name)
        assert got.tobytes() == want.tobytes()
    assert ds["valid"].dtype == bool
    assert ds["lift_mean"].attrs["units"] == "N"
    assert ds["axis"].values.tolist() == side["axes"][2]["values"]
    # No second copy: every quantity is a view of the one array the engine filled.
    base = ds["lift_mean"].values.base
    assert base is not None and ds["power_mean"].values.base is base


def test_sweep_to_files_is_the_cli_file(small, tmp_path):
    run_cli("sweep", small, "--backend", "cpu", "--out", tmp_path / "cli.npy", "-q")
    ds = fs.sweep(small, backend="cpu", out=tmp_path / "py.npy")
    assert (tmp_path / "py.npy").read_bytes() == (tmp_path / "cli.npy").read_bytes()
    a = json.loads((tmp_path / "py.json").read_text())
    b = json.loads((tmp_path / "cli.json").read_text())
    assert a == b or {k for k in a if a[k] != b[k]} <= {"spec_source"}
    np.testing.assert_array_equal(ds["lift_mean"].values.ravel(),
                                  np.load(tmp_path / "cli.npy")[:, 3])
    with pytest.raises(fs.OutputError) as e:
        fs.sweep(small, backend="cpu", out=tmp_path / "py.npy")
    assert str(e.value) == cli_error("sweep", small, "--backend", "cpu", "--out",
                                     tmp_path / "py.npy", "-q")


def test_sweep_to_zarr_equals_the_npy(small, tmp_path):
    pytest.importorskip("zarr")
    run_cli("sweep", small, "--backend", "cpu", "--out", tmp_path / "cli.npy", "-q")
    rows = np.load(tmp_path / "cli.npy")
    ds = fs.sweep(small, backend="cpu", out=tmp_path / "m.zarr")
    np.testing.assert_array_equal(ds["thrust_mean"].values.ravel(), rows[:, 4])
    assert ds["thrust_mean"].attrs["units"] == "N"


def test_random_sample_has_a_sample_dimension(small, tmp_path):
    spec = fs.Spec.load(small).with_({"sampling.mode": "random", "sampling.count": 50,
                                      "sampling.seed": 3})
    (tmp_path / "r.toml").write_text(str(spec))
    run_cli("sweep", tmp_path / "r.toml", "--backend", "cpu", "--out", tmp_path / "r.npy", "-q")
    rows = np.load(tmp_path / "r.npy")
    ds = fs.sweep(spec, backend="cpu")
    assert dict(ds.sizes) == {"sample": 50}
    np.testing.assert_array_equal(ds["alpha_mid_deg"].values, rows[:, 1])
    np.testing.assert_array_equal(ds["power_mean"].values, rows[:, 3 + list(ds.data_vars).index("power_mean")])


def test_reductions_are_the_cli_folder(small, tmp_path):
    run_cli("sweep", small, "--backend", "cpu", "--out", tmp_path / "cli", "--top", "5", "--by",
            "lift_mean", "--pareto", "max:lift_mean,min:power_mean", "--summary", "-q")
    got = fs.sweep(small, backend="cpu", top=5, by="lift_mean",
                   pareto="max:lift_mean,min:power_mean", summary=True)
    want_top = pd.read_csv(tmp_path / "cli" / "top.csv")
    pd.testing.assert_frame_equal(got.top, want_top)
    pd.testing.assert_frame_equal(got.pareto, pd.read_csv(tmp_path / "cli" / "pareto.csv"))
    assert got.summary == json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert got.kept is None and len(got.top) == 5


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
rotation_phase = 0.05
[model]
translational = "dickinson-form"
lift_coefficients = [0.3, 1.4]
drag_coefficients = [1.8, -1.5]
rotational = "constant"
rotational_coefficient = 1.4
axis = 0.25
[resolution]
time_samples = 200
blade_elements = 16
"""


def test_fit_equals_the_cli_report(tmp_path):
    spec = tmp_path / "fit.toml"
    spec.write_text(FIT_SPEC)
    # Forces made by the CLI's trace of a spec with other coefficients, written as the CSV.
    truth = fs.Spec.load(spec).with_(lift_coefficients=[0.25, 1.6], rotational_coefficient=1.55)
    tr = fs.trace(truth)
    fx, fy, fz = (tr[n].values for n in ("force_x", "force_y", "force_z"))
    t = tr["t"].values
    forces = pd.DataFrame({"t_s": t, "fx_N": fx, "fy_N": fy, "fz_N": fz})
    forces.to_csv(tmp_path / "forces.csv", index=False, float_format="%.17g")
    free = "lift_coefficients,drag_coefficients,rotational_coefficient"
    want = json.loads(run_cli("fit", spec, "--forces", tmp_path / "forces.csv", "--free", free,
                              "--json").stdout)
    got = fs.fit(spec, tmp_path / "forces.csv", free=free.split(","))
    assert got.report == want
    from_frame = fs.fit(spec, forces, free=free.split(","))
    assert from_frame.coefficients == got.coefficients
    from_tuple = fs.fit(spec, (t, fx, fy, fz), free=free)
    assert from_tuple.r2 == got.r2
    assert list(got.covariance.index) == want["covariance"]["order"]
    assert "dickinson-form" in str(got.spec)
    assert got.traces.sizes["t_s"] == len(t)


def test_fit_errors_are_the_cli_messages(tmp_path):
    spec = tmp_path / "fit.toml"
    spec.write_text(FIT_SPEC)
    (tmp_path / "f.csv").write_text("t_s,fx_N,fy_N,fz_N\n0,1,2,3\n0,1,2,3\n")
    with pytest.raises(fs.FitError) as e:
        fs.fit(spec, tmp_path / "f.csv", free="lift_coefficients")
    assert (e.value.line, e.value.column) == (3, 1)
    assert str(e.value) == cli_error("fit", spec, "--forces", tmp_path / "f.csv", "--free",
                                     "lift_coefficients")
    with pytest.raises(fs.FitError) as e:
        fs.fit(spec, ([0.0, 0.0], [1, 1], [2, 2], [3, 3]), free="lift_coefficients")
    assert str(e.value).startswith("<forces>:3: column 1 (t_s): t = 0 does not follow")


def test_force_map_query_and_invert(small, tmp_path):
    run_cli("sweep", small, "--backend", "reference", "--out", tmp_path / "m.npy", "-q")
    m = fs.ForceMap.open(tmp_path / "m.npy")
    q = m.query(stroke_amplitude_deg=[90, 120], alpha_mid_deg=35, axis=0.25)
    assert len(q) == 2
    cli = run_cli("table", "query", tmp_path / "m.npy", "--at",
                  "stroke_amplitude_deg=120,alpha_mid_deg=35,axis=0.25").stdout
    lift_line = next(l for l in cli.splitlines() if l.strip().startswith("lift_mean"))
    assert float(lift_line.split()[1]) == pytest.approx(q["lift_mean"][1], rel=1e-6)
    target = float(q["lift_mean"][1])
    inv = m.invert({"lift_mean": target}, fix={"stroke_amplitude_deg": 120, "axis": 0.25})
    assert inv["solutions"], inv
    assert inv["solutions"][0]["point"]["alpha_mid_deg"] == pytest.approx(35, abs=1e-6)
    with pytest.raises(fs.MapError, match="nosuch"):
        m.query(nosuch=1.0, alpha_mid_deg=35, axis=0.25)


def test_validate_passes_on_the_cpu(small):
    v = fs.validate(small, sample=20, backend="cpu")
    assert v.passed and v.checked > 0 and "bound" in v.text.lower()


def test_sensitivity_equals_the_cli(tmp_path):
    spec = EXAMPLES / "design-space.toml"
    want = json.loads(run_cli("sensitivity", spec, "--outputs", "lift_mean,power_mean", "--n",
                              "64", "--backend", "reference", "--json").stdout)
    got = fs.sensitivity(spec, ["lift_mean", "power_mean"], 64, backend="reference")
    for out, e in want["indices"].items():
        for kind, key in (("S1", "first"), ("ST", "total")):
            for p, est in zip(want["parameters"], e[key]):
                row = got.loc[(out, kind, p)]
                assert (row["value"], row["low"], row["high"]) == (est["value"], est["low"], est["high"])


def test_cli_entry_point_runs_the_command_line():
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-m", "flapsweep", "wing", "--preset", "mfi", "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout) == fs.wing("mfi")
    p = subprocess.run([sys.executable, "-m", "flapsweep", "trace", "/nonexistent.toml"],
                       capture_output=True, text=True)
    assert p.returncode == 1 and p.stderr.startswith("error: /nonexistent.toml")


def test_a_backend_that_is_not_there_is_a_device_error(small, tmp_path):
    with pytest.raises(fs.DeviceError) as e:
        fs.sweep(small, backend="metal")
    assert str(e.value) == cli_error("sweep", small, "--backend", "metal", "--out",
                                     tmp_path / "m.npy")
    with pytest.raises(fs.RequestError, match="allowed are auto"):
        fs.sweep(small, backend="cuda")
