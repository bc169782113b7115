"""Sweeps on a Dask cluster: the shards of a sweep (`flapsweep sweep --shard I/N`) as Dask tasks.

    from dask.distributed import Client
    import flapsweep.dask
    client = Client(cluster)          # LocalCluster, dask-jobqueue's SLURMCluster/PBSCluster, …
    ds = flapsweep.dask.sweep("big.toml", out="big.zarr", client=client, tasks=64)

A Zarr sweep's tasks write their own chunks of one store (a shard is whole chunks; each task
takes its own lock and leaves its completion record), always with `resume`: a task that failed,
or whose worker died, is run again by Dask and continues its shard. The store is then verified
as `flapsweep merge --out big.zarr` verifies it. With reductions (`top=`, `pareto=`, …) each
task reduces its shard into a folder of its own and the folders are merged as `flapsweep merge`
merges them: the bytes one unsharded run writes.
"""

from __future__ import annotations

import json
import os
import shutil
from typing import Any, Optional, Union

import xarray as xr

from . import _flapsweep
from ._api import REDUCTIONS, Reduced, _read_reduced, open_output
from ._spec import PathLike, Spec, as_spec


def _shard(spec: Spec, out: str, index: int, count: int, backend: str,
           reductions: Optional[str], chunk_rows: Optional[int]) -> tuple:
    """One shard, on a worker: resumed where a previous try left it (a reduced shard keeps
    nothing partial, so it starts again)."""
    result = _flapsweep.sweep(spec._inner, out, backend, None, reductions, (index, count),
                              reductions is not None, reductions is None, chunk_rows)
    return index, result.rows_done, os.fspath(result.out)


def sweep(
    spec: Union[Spec, PathLike],
    out: PathLike = "map.zarr",
    client: Any = None,
    tasks: Optional[int] = None,
    backend: str = "cpu",
    *,
    retries: int = 3,
    force: bool = False,
    chunk_rows: Optional[int] = None,
    **reductions: Any,
) -> Union[xr.Dataset, Reduced]:
    """Runs the sweep of `spec` as `tasks` shards (default: one per worker thread) on the Dask
    `client` (default: the current one) into the Zarr store `out`, and returns the store opened
    as a Dataset once every shard is verified. A task that raises is retried up to `retries`
    times; one whose worker dies is rescheduled by Dask; either continues its shard.

    With reductions (`keep=`, `top=`, `by=`, `min=`, `pareto=`, `summary=`), `out` is a folder:
    each task writes `NAME.shard-I-of-N.reduced` (as `flapsweep slurm` does), and the folders are merged into `out`; the
    answers are returned as a `Reduced`. `force=True` replaces an existing output first.
    """
    from dask.distributed import default_client

    spec = as_spec(spec)
    client = client or default_client()
    if tasks is None:
        tasks = max(1, sum(client.nthreads().values()))
    unknown = set(reductions) - set(REDUCTIONS)
    if unknown:
        raise TypeError(f"sweep() got unexpected keyword argument(s) {', '.join(sorted(unknown))}")
    asked = {k: reductions.get(k, False if k in ("min", "summary") else None) for k in REDUCTIONS}
    reduced = any(v not in (None, False) for v in asked.values())
    out = os.fspath(out)
    if reduced:
        request = json.dumps(asked)
        if force and os.path.exists(out):
            shutil.rmtree(out)
    else:
        request = None
        if not out.endswith(".zarr"):
            raise _flapsweep.RequestError(
                f"out = {out}: flapsweep.dask writes a Zarr store (name it .zarr), or reductions "
                "into a folder; an NPY sweep's shards are joined with `flapsweep merge`")
        if force and os.path.exists(out):
            shutil.rmtree(out)
    futures = [
        client.submit(_shard, spec, out, i, tasks, backend, request, chunk_rows,
                      retries=retries, pure=False, key=f"flapsweep-shard-{i}-of-{tasks}")
        for i in range(tasks)
    ]
    # Each shard's output: its own folder (reductions), or the one store.
    parts = [part for _, _, part in client.gather(futures)]
    if reduced:
        files = _flapsweep.merge_reduced(out, parts, True)
        for p in parts:
            shutil.rmtree(p, ignore_errors=True)
        return _read_reduced(out, files)
    _flapsweep.verify_store(out)
    return open_output(out)
