"""The engine's commands as functions: each a thin call into `flapsweep._flapsweep`, its result
as NumPy, xarray and pandas objects."""

from __future__ import annotations

import functools
import json
import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Union

import numpy as np
import pandas as pd
import xarray as xr

from . import _flapsweep
from ._flapsweep import RequestError
from ._spec import PathLike, Spec, as_spec

Progress = Union[None, bool, Callable[[int, int], Any]]

#: The reduction keywords of `sweep` (the command line's flags and the `[output]` keys).
REDUCTIONS = ("keep", "top", "by", "min", "pareto", "summary")


def wing(preset: Optional[str] = None, csv: Optional[PathLike] = None) -> dict:
    """A wing's morphology, as `flapsweep wing --json` prints it: `name`, `length_m`,
    `area_m2`, `mean_chord_m`, `aspect_ratio`, `r1_hat` … `r3_hat`, … (SI units)."""
    return json.loads(_flapsweep.wing(preset, None if csv is None else os.fspath(csv)))


def trace(spec: Union[Spec, PathLike], index: Optional[int] = None) -> xr.Dataset:
    """One wingbeat of the spec's combination (or combination `index` of a sweep) on the f64
    reference: every column of `flapsweep trace`'s CSV as a variable over time `t`, with
    `units`; the stroke averages in `attrs["stroke_averages"]`. `.to_pandas()` gives the CSV's
    table."""
    spec = as_spec(spec)
    rows, columns, averages = _flapsweep.trace(spec._inner, index)
    (t_name, t_unit), rest = columns[0], columns[1:]
    data = {name: (t_name, rows[:, i + 1], {"units": unit}) for i, (name, unit) in enumerate(rest)}
    names = [c[0] for c in _flapsweep.columns(spec._inner)][len(spec.axes):-1]
    return xr.Dataset(
        data,
        coords={t_name: (t_name, rows[:, 0], {"units": t_unit})},
        attrs={"spec": spec.text, "stroke_averages": dict(zip(names, averages))},
    )


def _bar(progress: Progress, what: str):
    """The progress callback: the caller's, a tqdm bar (`progress=True`), or none."""
    if progress is None or progress is False:
        return None, None
    if callable(progress):
        return progress, None
    from tqdm.auto import tqdm

    bar = tqdm(total=0, unit=" rows", desc=what)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar


def _run(call, progress: Progress, what: str):
    callback, bar = _bar(progress, what)
    try:
        return call(callback)
    finally:
        if bar is not None:
            bar.close()


def dataset(rows: np.ndarray, columns: Sequence[tuple], sidecar: Mapping) -> xr.Dataset:
    """Rows of a sweep (rows × columns, `RowLayout`) as a Dataset, sharing their memory: a grid
    over its axes (each quantity a strided view of its column), a sample over `sample`."""
    axes = sidecar["axes"]
    n_axes = len(axes)
    attrs = {"flapsweep": json.dumps(sidecar)}
    variables = {}
    if sidecar["sampling"] == "Grid":  # else "Random { … }" or "Sobol { … }"
        shape = tuple(len(a["values"]) for a in axes)
        dims = tuple(a["name"] for a in axes)
        coords = {a["name"]: (a["name"], np.asarray(a["values"], dtype=np.float64),
                              {"units": c[1], "long_name": c[2]})
                  for a, c in zip(axes, columns)}
    else:
        shape, dims = (rows.shape[0],), ("sample",)
        coords = {c[0]: ("sample", rows[:, i], {"units": c[1], "long_name": c[2]})
                  for i, c in enumerate(columns[:n_axes])}
    for i, (name, unit, long_name) in enumerate(columns[n_axes:], start=n_axes):
        column = rows[:, i]
        if name == "valid":
            column = column != 0
        variables[name] = (dims, column.reshape(shape), {"units": unit, "long_name": long_name})
    return xr.Dataset(variables, coords=coords, attrs=attrs)


@dataclass
class Reduced:
    """The answers of a reduced sweep: the kept rows, the top K, the Pareto front (DataFrames,
    `None` where not asked for), the summary (a dict), and the folder's files."""

    kept: Optional[pd.DataFrame] = None
    top: Optional[pd.DataFrame] = None
    pareto: Optional[pd.DataFrame] = None
    summary: Optional[dict] = None
    files: list = field(default_factory=list)


def _read_reduced(folder: str, files: Sequence[str]) -> Reduced:
    out = Reduced(files=[os.fspath(f) for f in files])
    for name in ("kept", "top", "pareto"):
        path = os.path.join(folder, f"{name}.csv")
        if os.path.exists(path):
            setattr(out, name, pd.read_csv(path))
    path = os.path.join(folder, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            out.summary = json.load(f)
    return out


def open_output(out: PathLike) -> xr.Dataset:
    """The Dataset of a sweep's output: a Zarr store (opened lazily with xarray), or an NPY or
    CSV file with its sidecar (the NPY memory-mapped)."""
    out = os.fspath(out)
    if out.endswith(".zarr"):
        return xr.open_zarr(out)
    with open(os.path.splitext(out)[0] + ".json") as f:
        sidecar = json.load(f)
    if out.endswith(".npy"):
        rows = np.load(out, mmap_mode="r")
    else:
        rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2,
                          dtype=np.float32 if sidecar["dtype"] == "<f4" else np.float64)
    meaning = {q["name"]: q["meaning"] for q in sidecar["quantities"]}
    columns = [(c["name"], c["unit"], meaning.get(c["name"], "")) for c in sidecar["columns"]]
    return dataset(rows, columns, sidecar)


def sweep(
    spec: Union[Spec, PathLike],
    backend: str = "auto",
    out: Optional[PathLike] = None,
    *,
    keep: Optional[str] = None,
    top: Optional[int] = None,
    by: Optional[str] = None,
    min: bool = False,
    pareto: Optional[str] = None,
    summary: bool = False,
    shard: Optional[tuple] = None,
    force: bool = False,
    resume: bool = False,
    adapter: Optional[str] = None,
    chunk_rows: Optional[int] = None,
    zarr_chunk_kib: Optional[int] = None,
    on_device_error: str = "fail",
    progress: Progress = None,
):
    """Sweeps the spec's grid or sample on `backend` (`auto`, `cpu`, `reference`, `vulkan`, …).

    - No `out`: an `xarray.Dataset` in memory, the axes as dimensions and coordinates (a random
      or Sobol' sample: dimension `sample`), every quantity a variable with `units` and
      `long_name`, `valid` as booleans. The values are the NPY's that `flapsweep sweep` writes;
      the engine fills one array, which the Dataset's variables view.
    - `out="map.npy"`, `.csv` or `.zarr`: the file the command line writes (locked, resumable
      with `resume=True`, replaced only with `force=True`), opened as a Dataset.
    - `keep=`, `top=`/`by=`/`min=`, `pareto=`, `summary=` (or the spec's `[output]` table when
      `out` is a folder): a `Reduced` of the answers, without the dense map; into `out` when
      given, else a temporary folder.

    `progress`: a callable `(done, total)`, or `True` for a tqdm bar. Ctrl-C stops the run at
    its next safe point (a file keeps its durable rows for `resume=True`) and raises
    `KeyboardInterrupt`.
    """
    spec = as_spec(spec)
    asked = {"keep": keep, "top": top, "by": by, "min": min, "pareto": pareto,
             "summary": summary}
    reduced = any(v not in (None, False) for v in asked.values())
    scratch = None
    if reduced and out is None:
        scratch = tempfile.mkdtemp(prefix="flapsweep-")
        out = os.path.join(scratch, "answers")
    try:
        result = _run(lambda cb: _flapsweep.sweep(
            spec._inner, None if out is None else os.fspath(out), backend, adapter,
            json.dumps(asked) if reduced else None, shard, force, resume, chunk_rows,
            zarr_chunk_kib, on_device_error, cb), progress, "sweep")
        if result.rows is not None:
            return dataset(result.rows, _flapsweep.columns(spec._inner),
                           json.loads(result.sidecar))
        if result.files or reduced:
            return _read_reduced(os.fspath(result.out), result.files)
        if shard is not None or not os.path.isfile(os.path.splitext(result.out)[0] + ".json") \
                and not os.fspath(result.out).endswith(".zarr"):
            return result  # a shard's part, or a device written straight to (no sidecar)
        return open_output(result.out)
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)


def sensitivity(
    spec: Union[Spec, PathLike],
    outputs: Union[str, Sequence[str]],
    n: int,
    second_order: bool = False,
    *,
    backend: str = "auto",
    batches: int = 16,
    adapter: Optional[str] = None,
    evaluations: Optional[PathLike] = None,
    force: bool = False,
    progress: Progress = None,
) -> pd.DataFrame:
    """Sobol' indices of the swept parameters for `outputs`, from Saltelli's design of `n` base
    points (a power of two), as `flapsweep sensitivity` computes them: a DataFrame indexed by
    (output, index, parameter) with `value`, `low`, `high` (95 % intervals); index is S1, ST and,
    with `second_order`, S2 (parameter `"a × b"`)."""
    spec = as_spec(spec)
    if isinstance(outputs, str):
        outputs = [o.strip() for o in outputs.split(",")]
    got = _run(lambda cb: _flapsweep.sensitivity(
        spec._inner, list(outputs), int(n), second_order, batches, backend, adapter,
        None if evaluations is None else os.fspath(evaluations), force, cb),
        progress, "sensitivity")
    got = json.loads(got)
    names = got["parameters"]
    records = []
    for output, e in got["indices"].items():
        for kind, key in (("S1", "first"), ("ST", "total")):
            for p, est in zip(names, e[key]):
                records.append((output, kind, p, est["value"], est["low"], est["high"]))
        for i, row in enumerate(e["second"] or []):
            for j, est in enumerate(row):
                if est is not None:
                    records.append((output, "S2", f"{names[i]} × {names[j]}", est["value"],
                                    est["low"], est["high"]))
    df = pd.DataFrame.from_records(
        records, columns=["output", "index", "parameter", "value", "low", "high"])
    df = df.set_index(["output", "index", "parameter"])
    df.attrs = {k: v for k, v in got.items() if k != "indices"}
    return df


class FitResult:
    """A fit of the model's linear coefficients: `flapsweep fit --json`'s report as attributes
    (`coefficients`, `standard_errors`, `covariance`, `condition_number`, `k_forces`, `r2`,
    `n_samples`, `cycles`, `warnings`; all of it in `report`), the spec with the fitted values
    (`spec`) and the per-sample traces (`traces`, the `--out` CSV's columns over `t_s`). `spec`
    and `traces` are made when first read."""

    def __init__(self, spec: Spec, report: dict, traces: np.ndarray, header: list):
        self.report = report
        self.coefficients: dict = report["coefficients"]
        self.standard_errors: dict = report["standard_errors"]
        self.condition_number: Optional[float] = report["condition_number"]
        self.k_forces: Optional[float] = report["k_forces"]
        self.r2: dict = report["r2"]
        self.n_samples: int = report["n_samples"]
        self.cycles: float = report["cycles"]
        self.warnings: list = report["warnings"]
        self._given, self._traces, self._header = spec, traces, header

    @property
    def covariance(self) -> pd.DataFrame:
        """The coefficients' covariance, labelled by spec key (a vector key's components as
        `key[0]`, `key[1]`)."""
        order = self.report["covariance"]["order"]
        matrix = self.report["covariance"]["matrix"] or np.zeros((0, 0))
        return pd.DataFrame(matrix, index=order, columns=order)

    @functools.cached_property
    def spec(self) -> Spec:
        """The spec with the fitted values written into its `[model]` table."""
        changes = []
        for line in self.report["spec_snippet"].splitlines()[1:]:
            if " = " in line:
                key, value = line.split(" = ", 1)
                changes.append(("model", key, value))
        return Spec(self._given._inner.with_changes(changes)) if changes else self._given

    @functools.cached_property
    def traces(self) -> xr.Dataset:
        """Per sample: the measured force, the model's, its translational, rotational and
        added-mass terms, and the residual (N), over `t_s`."""
        t, header = self._traces, self._header
        data = {c: ("t_s", t[:, i], {"units": "N"}) for i, c in enumerate(header) if i}
        return xr.Dataset(data, coords={"t_s": ("t_s", t[:, 0], {"units": "s"})})

    def __str__(self) -> str:
        return self.report["spec_snippet"]

    def __repr__(self) -> str:
        return f"<FitResult {self.coefficients} r2={self.r2.get('total')}>"


def _forces(forces: Any) -> tuple:
    """`(t, f)`: from a DataFrame with the CSV's columns, a `(t, fx, fy, fz)` tuple, or a
    file's path (read as `flapsweep fit --forces` reads it)."""
    if isinstance(forces, (str, os.PathLike)):
        t, f = _flapsweep.read_forces(os.fspath(forces))
        return t, f, os.fspath(forces)
    if isinstance(forces, pd.DataFrame):
        missing = [c for c in ("t_s", "fx_N", "fy_N", "fz_N") if c not in forces.columns]
        if missing:
            raise RequestError(f"forces: the DataFrame has no column {', '.join(missing)} "
                               "(expected t_s, fx_N, fy_N, fz_N)")
        t = forces["t_s"].to_numpy(np.float64)
        f = forces[["fx_N", "fy_N", "fz_N"]].to_numpy(np.float64)
        return t, f, "<forces>"
    t, fx, fy, fz = forces
    f = np.stack([np.asarray(x, dtype=np.float64) for x in (fx, fy, fz)], axis=1)
    return np.asarray(t, dtype=np.float64), f, "<forces>"


def fit(
    spec: Union[Spec, PathLike],
    forces: Any,
    free: Union[str, Sequence[str]] = (),
    window: Optional[tuple] = None,
    ridge: Optional[float] = None,
) -> FitResult:
    """Fits the `free` coefficients (spec keys: `lift_coefficients`, `drag_coefficients`,
    `rotational_coefficient`, `added_mass_scale`, or a component `lift_coefficients[0]`) of a
    one-combination spec to measured forces (stroke-plane frame, N, at increasing times), as
    `flapsweep fit` does. `forces`: a DataFrame with columns `t_s, fx_N, fy_N, fz_N`, a tuple
    `(t, fx, fy, fz)`, or a CSV path. `free=()`: the residual of the spec as it is."""
    spec = as_spec(spec)
    if not isinstance(free, str):
        free = ",".join(free)
    t, f, file = _forces(forces)
    t = np.ascontiguousarray(t, dtype=np.float64)
    f = np.ascontiguousarray(f, dtype=np.float64)
    report, traces, header = _flapsweep.fit_forces(spec._inner, t, f, free, window, ridge, file)
    return FitResult(spec, json.loads(report), traces, header)


class ForceMap:
    """A grid sweep's map (NPY file or Zarr store) for multilinear lookup and inversion, as
    `flapsweep table query` and `table invert` do."""

    __slots__ = ("_inner",)

    def __init__(self, inner: Any):
        self._inner = inner

    @classmethod
    def open(cls, path: PathLike) -> "ForceMap":
        """Opens a grid sweep's `.npy` (with its sidecar) or `.zarr` store."""
        return cls(_flapsweep.ForceMap.open(os.fspath(path)))

    @property
    def axes(self) -> list:
        """`(name, unit, values, choices)` of each axis."""
        return self._inner.axes

    @property
    def columns(self) -> list:
        """`(name, unit)` of each column: the axes, the quantities, `valid`."""
        return self._inner.columns

    def query(self, clamp: bool = False, **at: Any) -> pd.DataFrame:
        """The map at the points `at` (every axis by name, each a number or an array; arrays are
        broadcast against each other): one row per point, every column."""
        if not at:
            raise RequestError("query: give every axis by name, e.g. query(alpha_mid_deg=45, …)")
        names = list(at)
        values = np.broadcast_arrays(*[np.asarray(at[n], dtype=np.float64) for n in names])
        shape = values[0].shape
        points = np.ascontiguousarray(np.stack([v.ravel() for v in values], axis=1))
        got = self._inner.query(names, points, clamp)
        df = pd.DataFrame(got, columns=[c[0] for c in self.columns])
        df.attrs["shape"] = shape
        return df

    def invert(
        self,
        target: Mapping[str, float],
        fix: Optional[Mapping[str, float]] = None,
        weights: Optional[Mapping[str, float]] = None,
        max: int = 10,
        tolerance: float = 1e-9,
    ) -> dict:
        """Every point of the map whose interpolated quantities equal `target` (at most `max`,
        best first), with `fix` holding axes fixed: `{"solutions": [{"point", "values",
        "residual"}, …], "found", "bracketing_cells", "nearest"}`."""
        return json.loads(self._inner.invert(
            [(k, float(v)) for k, v in target.items()],
            [(k, float(v)) for k, v in (fix or {}).items()],
            [(k, float(v)) for k, v in (weights or {}).items()], max, tolerance))


@dataclass
class Validation:
    """The outcome of `validate`: the backend's line, the report as the command line prints it,
    values checked, and those over the bound."""

    backend: str
    text: str
    checked: int
    failures: int

    @property
    def passed(self) -> bool:
        return self.failures == 0

    def __str__(self) -> str:
        return self.text


def validate(
    spec: Union[Spec, PathLike, None] = None,
    sample: Optional[int] = None,
    *,
    seed: int = 1,
    backend: str = "auto",
    adapter: Optional[str] = None,
    worst: int = 8,
) -> Validation:
    """Checks `backend` (a GPU, or `cpu` in f32) against the f64 reference on `sample`
    combinations of the spec (all if None; the built-in hover map if no spec), with the stated
    forward-error bound, as `flapsweep validate` does."""
    spec = Spec.hover_map() if spec is None else as_spec(spec)
    line, text, checked, failures = _flapsweep.validate_spec(
        spec._inner, sample, seed, backend, adapter, worst)
    return Validation(line, text, checked, failures)
