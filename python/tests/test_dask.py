"""flapsweep.dask on a LocalCluster of 2 worker processes: the sharded store equals the
unsharded one value for value, also when a worker is killed during its task."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import flapsweep as fs
from conftest import SMALL

distributed = pytest.importorskip("distributed")
pytest.importorskip("zarr")
import flapsweep.dask  # noqa: E402

# 400,000 combinations: each shard runs for a second or more, long enough to be killed mid-task.
MID = SMALL.replace("stroke_amplitude_deg = [90, 120, 160]",
                    "stroke_amplitude_deg = { from = 60, to = 180, steps = 2000 }") \
           .replace("steps = 4 }", "steps = 40 }") \
           .replace("time_samples = 32", "time_samples = 128")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as c:
        yield c


def same(a, b):
    for name in b.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    for name in b.coords:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_sharded_store_equals_the_unsharded(client, tmp_path):
    spec = fs.Spec.from_toml(MID)
    whole = fs.sweep(spec, backend="cpu", out=tmp_path / "whole.zarr")
    got = fs.dask.sweep(spec, out=tmp_path / "sharded.zarr", client=client, tasks=4,
                        backend="cpu")
    same(got, whole)
    assert len(os.listdir(tmp_path / "sharded.zarr" / "shards")) == 4


def test_a_worker_killed_mid_task_still_gives_the_store(client, tmp_path):
    spec = fs.Spec.from_toml(MID)
    whole = fs.sweep(spec, backend="cpu", out=tmp_path / "whole.zarr")
    pids = client.run(os.getpid)  # worker address → pid
    killed = []

    def busy():
        return [w for w, tasks in client.processing().items()
                if any("flapsweep-shard" in str(k) for k in tasks)]

    def kill_one():
        # Once the store exists and the shards have run a moment (so that the killed one has
        # durable rows to resume from), kill the process of a worker that is running a shard.
        # Eight shards on two workers keep both busy for several rounds, so one is always
        # found busy, however loaded the machine.
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if busy() and (tmp_path / "k.zarr" / "zarr.json").exists():
                time.sleep(0.2)
                now = busy()
                if now:
                    os.kill(pids[now[0]], signal.SIGKILL)
                    killed.append(now[0])
                    return
            time.sleep(0.02)

    t = threading.Thread(target=kill_one)
    t.start()
    got = fs.dask.sweep(spec, out=tmp_path / "k.zarr", client=client, tasks=8, backend="cpu",
                        chunk_rows=1024)
    t.join()
    assert killed, "no worker was killed: the test did not test a failure"
    same(got, whole)


def test_reduced_shards_merge_to_the_unsharded_answers(client, tmp_path):
    spec = fs.Spec.from_toml(SMALL)
    whole = fs.sweep(spec, backend="cpu", top=5, by="lift_mean", summary=True)
    got = fs.dask.sweep(spec, out=tmp_path / "ans.reduced", client=client, tasks=3,
                        backend="cpu", top=5, by="lift_mean", summary=True)
    assert got.top.equals(whole.top)
    assert got.summary == whole.summary
