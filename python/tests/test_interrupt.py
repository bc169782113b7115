"""Ctrl-C: a sweep in a child process gets SIGINT mid-run; it raises KeyboardInterrupt soon,
keeps its durable rows, and `resume=True` finishes the file the uninterrupted run writes."""

import json
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np

from conftest import SMALL, run_cli

# Enough combinations that a debug build takes several seconds on the CPU.
BIG = SMALL.replace("stroke_amplitude_deg = [90, 120, 160]",
                    "stroke_amplitude_deg = { from = 60, to = 180, steps = 2000 }") \
           .replace("steps = 4 }", "steps = 40 }") \
           .replace("time_samples = 32", "time_samples = 128")

CHILD = textwrap.dedent("""
    import sys, time, flapsweep as fs
    spec, out = sys.argv[1], sys.argv[2]
    said = []
    def progress(done, total):
        if done > 0 and not said:
            said.append(done)
            print("started", flush=True)
    try:
        fs.sweep(spec, backend="cpu", out=out, progress=progress, chunk_rows=2048)
    except KeyboardInterrupt:
        print("interrupted", time.monotonic(), flush=True)
        sys.exit(130)
    print("finished", flush=True)
""")


def test_ctrl_c_stops_a_sweep_and_resume_completes_it(tmp_path):
    spec = tmp_path / "big.toml"
    spec.write_text(BIG)
    out = tmp_path / "big.npy"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(spec), str(out)],
                             stdout=subprocess.PIPE, text=True)
    # The signal goes as soon as the child reports its first rows: the run has seconds left
    # (a run that finished first would say "finished" below and fail the test).
    assert child.stdout.readline().strip() == "started"
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    lines = child.stdout.read().split()
    assert child.wait(timeout=60) == 130, lines
    assert lines[0] == "interrupted", lines
    # Within ~0.1 s of CPU work (the fast path's stop checks), plus a slice, a chunk's sync and
    # the interpreter's start of the handler; generous for a shared, debug-built machine.
    assert float(lines[1]) - sent < 2.0, float(lines[1]) - sent
    manifest = tmp_path / ".big.npy.manifest.json"
    assert not out.exists() and manifest.exists()
    kept = json.loads(manifest.read_text())
    import flapsweep as fs
    fs.sweep(spec, backend="cpu", out=out, resume=True)
    run_cli("sweep", spec, "--backend", "cpu", "--out", tmp_path / "whole.npy", "-q")
    assert out.read_bytes() == (tmp_path / "whole.npy").read_bytes()
    assert kept  # the manifest recorded durable rows
    assert np.load(out).shape[0] == fs.Spec.load(spec).combinations
