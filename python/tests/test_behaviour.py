"""What a Python user relies on: the GIL is released while the engine runs, progress reaches
the callback, the in-memory map is one array."""

import threading
import time

import numpy as np
import pytest

import flapsweep as fs
from conftest import SMALL

MANY = SMALL.replace("stroke_amplitude_deg = [90, 120, 160]",
                     "stroke_amplitude_deg = { from = 60, to = 180, steps = 1000 }") \
            .replace("steps = 4 }", "steps = 40 }") \
            .replace("time_samples = 32", "time_samples = 128")


def test_the_gil_is_released_during_a_sweep():
    spec = fs.Spec.from_toml(MANY)
    done = threading.Event()
    spins = []

    def sweep():
        fs.sweep(spec, backend="cpu")
        done.set()

    t = threading.Thread(target=sweep)
    start = time.perf_counter()
    t.start()
    n = 0
    while not done.is_set():
        n += 1
        if n % 10000 == 0:
            spins.append(time.perf_counter() - start)
    t.join()
    took = time.perf_counter() - start
    # Python code ran throughout the call: ticks spread over its whole length, not bunched at
    # its end (as they would be if the call held the GIL).
    assert took > 0.2, "the sweep was too short to tell"
    assert spins and spins[0] < 0.5 * took, (spins[:3], took)


def test_progress_reaches_the_callback():
    spec = fs.Spec.from_toml(MANY)
    seen = []
    fs.sweep(spec, backend="cpu", chunk_rows=4096, progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1] == (spec.combinations, spec.combinations)
    assert all(t == spec.combinations for _, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_an_exception_in_the_callback_stops_the_run():
    spec = fs.Spec.from_toml(MANY)

    def stop(done, total):
        raise RuntimeError("enough")

    try:
        fs.sweep(spec, backend="cpu", chunk_rows=4096, progress=stop)
    except RuntimeError as e:
        assert str(e) == "enough"
    else:
        raise AssertionError("the callback's exception was not raised")


def test_the_map_is_one_array():
    ds = fs.sweep(fs.Spec.from_toml(SMALL), backend="cpu")
    root = ds["lift_mean"].values
    while isinstance(root.base, np.ndarray):
        root = root.base
    # The root array is the engine's own buffer (rust-numpy's container of the Rust Vec), not a
    # copy, and every quantity is a view of it.
    assert type(root.base).__name__ == "PySliceContainer"
    names = [v for v in ds.data_vars if v != "valid"]
    assert root.size == 60 * (3 + len(names) + 1) and root.dtype == np.float32
    for name in names:
        assert np.shares_memory(ds[name].values, root), name


def test_progress_true_draws_a_tqdm_bar(capsys):
    pytest.importorskip("tqdm")  # the `progress` extra; .ci/test installs it
    spec = fs.Spec.from_toml(MANY)
    fs.sweep(spec, backend="cpu", chunk_rows=4096, progress=True)
    err = capsys.readouterr().err
    assert "sweep" in err and f"{spec.combinations}/{spec.combinations}" in err, err[-300:]
