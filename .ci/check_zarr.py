#!/usr/bin/env python3
"""A Zarr store written by `flapsweep sweep --out NAME.zarr`, opened by xarray as a user would.

Usage: check_zarr.py FLAPSWEEP_BINARY

Sweeps one small grid spec twice, to an NPY file and to a Zarr store (both on the CPU path), and
checks that `xarray.open_zarr` gives a labelled Dataset: one dimension per axis with its
coordinates and units, every quantity of the NPY sidecar with `units` and `long_name` and the
NPY's values, the `valid` flag, and `.sel(axis=value)` picking a node; that the root attributes
are flat strings (the sidecar as JSON text, no `incomplete` marker on a whole store) so that
`ds.to_netcdf()` writes the Dataset and reads back equal; and that a store of which one shard of
two has run carries `incomplete` until the other has. Exits non-zero on the first failed check;
the last line counts the checks.
"""

import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import xarray as xr

SPEC = """[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = { from = 0.1, to = 0.3, steps = 3 }
stroke_amplitude_deg = { from = 60, to = 180, steps = 7 }
alpha_mid_deg = { from = 10, to = 80, steps = 11 }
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
        print(f"check_zarr: FAILED: {what}", file=sys.stderr)
        print(f"{passed} passed, 1 failed")
        sys.exit(1)
    passed += 1


def main():
    binary = pathlib.Path(sys.argv[1]).resolve()
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        (d / "s.toml").write_text(SPEC)
        for out in ["map.npy", "map.zarr"]:
            # A small chunk, so that the store has several chunks along the grid.
            subprocess.run(
                [binary, "sweep", "s.toml", "--out", out, "--backend", "cpu", "-q",
                 "--zarr-chunk-kib", "1"],
                cwd=d, check=True)
        side = json.loads((d / "map.json").read_text())
        table = np.load(d / "map.npy")
        axes = [a["name"] for a in side["axes"]]
        shape = tuple(len(a["values"]) for a in side["axes"])
        columns = [c["name"] for c in side["columns"]]

        ds = xr.open_zarr(d / "map.zarr")
        check(tuple(ds.sizes[a] for a in axes) == shape, f"dims {dict(ds.sizes)} != {shape}")
        for a in side["axes"]:
            c = ds[a["name"]]
            check(c.dims == (a["name"],), f"coordinate {a['name']} dims {c.dims}")
            check(np.array_equal(c.values, np.array(a["values"])), f"coordinate {a['name']} values")
            check(c.attrs.get("units") == a["unit"], f"coordinate {a['name']} units {c.attrs}")
            check(bool(c.attrs.get("long_name")), f"coordinate {a['name']} has no long_name")
        for q in side["quantities"]:
            v = ds[q["name"]]
            check(v.dims == tuple(axes), f"{q['name']} dims {v.dims}")
            check(v.attrs.get("units") == q["unit"], f"{q['name']} units {v.attrs}")
            name = v.attrs.get("long_name")
            check(bool(name) and name != q["name"], f"{q['name']} long_name {name!r}: a plain name")
            want = table[:, columns.index(q["name"])].reshape(shape)
            check(v.dtype == want.dtype, f"{q['name']} dtype {v.dtype} != {want.dtype}")
            check(np.array_equal(v.values, want, equal_nan=True), f"{q['name']} values != NPY")
        valid = ds["valid"]
        check(valid.dtype == bool, f"valid dtype {valid.dtype}")
        check("units" in valid.attrs and bool(valid.attrs.get("long_name")), "valid attributes")
        check(np.array_equal(valid.values, table[:, columns.index("valid")].reshape(shape) != 0),
              "valid != NPY")
        # A labelled selection, as the README shows it.
        a0 = side["axes"][1]
        x = a0["values"][3]
        picked = ds.lift_mean.sel({a0["name"]: x})
        check(picked.dims == tuple(n for n in axes if n != a0["name"]), f"sel dims {picked.dims}")
        want = table[:, columns.index("lift_mean")].reshape(shape)[:, 3, :]
        check(np.array_equal(picked.values, want), "sel values != NPY")

        # Flat, string-valued root attributes: the sidecar as JSON text; NetCDF takes them.
        check(all(isinstance(v, str) for v in ds.attrs.values()), f"root attributes {ds.attrs}")
        check(json.loads(ds.attrs["flapsweep"])["spec"] == side["spec"], "the sidecar attribute")
        check("incomplete" not in ds.attrs, "a whole store is not marked incomplete")
        ds.to_netcdf(d / "map.nc")
        back = xr.open_dataset(d / "map.nc")
        for name in ds.data_vars:
            check(np.array_equal(back[name].values, ds[name].values, equal_nan=True),
                  f"{name} after to_netcdf")
        check(back.attrs["flapsweep"] == ds.attrs["flapsweep"], "attributes after to_netcdf")
        back.close()

        # A store that one shard of two has written: marked, as the README says to check.
        # (A larger grid, 2,121 combinations: 1 KiB chunks of the first make only one chunk.)
        (d / "b.toml").write_text(SPEC.replace("to = 80, steps = 11", "to = 80, steps = 101"))

        def shard(out, *extra):
            subprocess.run(
                [binary, "sweep", "b.toml", "--out", out, "--backend", "cpu", "-q",
                 "--zarr-chunk-kib", "1", *extra], cwd=d, check=True)
        shard("whole.zarr")
        ds = xr.open_zarr(d / "whole.zarr")
        shard("part.zarr", "--shard", "0/2")
        part = xr.open_zarr(d / "part.zarr")
        check("incomplete" in part.attrs, f"a store with a shard missing: {part.attrs.keys()}")
        check(not bool(part.valid.all()), "the missing shard's rows are not valid")
        shard("part.zarr", "--shard", "1/2")
        part = xr.open_zarr(d / "part.zarr")
        check("incomplete" not in part.attrs, "the store once both shards have run")
        check(np.array_equal(part.lift_mean.values, ds.lift_mean.values, equal_nan=True),
              "the sharded store's values")
    print(f"check_zarr: {passed} passed, 0 failed")


main()
