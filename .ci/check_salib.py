#!/usr/bin/env python3
"""SALib on flapsweep's own model evaluations: the Sobol' indices must agree.

Runs `flapsweep sensitivity SPEC --json --evaluations Y.npy` (first order alone, then with
--second-order), feeds each output's column of Y to SALib's `sobol.analyze` and compares S1,
ST (and S2) with flapsweep's JSON. Both read the same numbers in the same layout (per base point
A, AB_1..AB_D, [BA_1..BA_D,] B) and use the same estimators: SALib centres and scales Y by its
mean and standard deviation, then takes S1 by Saltelli et al. 2010, ST by Jansen 1999 and S2 by
Saltelli 2002, each over the population variance of A and B; flapsweep centres by the same mean
in-stream. So they differ only by rounding: |flapsweep - SALib| <= 1e-10 + 1e-9 |SALib|.
SALib's intervals (bootstrap) and flapsweep's (batch means) are different methods and are not
compared.

Usage: check_salib.py FLAPSWEEP_BINARY [SPEC] [--n 2^10] [--backend cpu]
Needs `pip install SALib numpy`.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from SALib.analyze import sobol

ABS, REL = 1e-10, 1e-9


def close(ours, theirs):
    return abs(ours - theirs) <= ABS + REL * abs(theirs)


def check(binary, spec, n, backend, second_order, folder):
    y_path = os.path.join(folder, "y2.npy" if second_order else "y1.npy")
    cmd = [binary, "sensitivity", spec, "--n", n, "--json", "--backend", backend,
           "--evaluations", y_path, "--force"]
    if second_order:
        cmd.append("--second-order")
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{run.stderr}")
    ours = json.loads(run.stdout)
    names = ours["parameters"]
    d = len(names)
    if ours["skipped_base_points"] != 0:
        sys.exit(f"{spec}: {ours['skipped_base_points']} base points were invalid; "
                 "SALib cannot skip them, choose a spec without invalid combinations")
    table = np.load(y_path)
    rows = ours["n"] * (2 * d + 2 if second_order else d + 2)
    if table.shape[0] != rows or table.shape[1] != d + len(ours["indices"]):
        sys.exit(f"{y_path}: shape {table.shape}, expected ({rows}, {d + len(ours['indices'])})")
    problem = {"num_vars": d, "names": names, "bounds": [[0.0, 1.0]] * d}
    failures, worst = [], 0.0
    for k, (output, idx) in enumerate(ours["indices"].items()):
        y = table[:, d + k]
        si = sobol.analyze(problem, y, calc_second_order=second_order,
                           num_resamples=10, seed=1)
        pairs = [("S1", i, None, idx["first"][i]["value"], si["S1"][i]) for i in range(d)]
        pairs += [("ST", i, None, idx["total"][i]["value"], si["ST"][i]) for i in range(d)]
        if second_order:
            pairs += [("S2", i, j, idx["second"][i][j]["value"], si["S2"][i][j])
                      for i in range(d) for j in range(i + 1, d)]
        for kind, i, j, a, b in pairs:
            worst = max(worst, abs(a - b))
            if not close(a, b):
                label = names[i] if j is None else f"{names[i]} x {names[j]}"
                failures.append(f"{output} {kind} {label}: flapsweep {a!r}, SALib {b!r}")
    order = "S1, ST, S2" if second_order else "S1, ST"
    print(f"SALib {order} of {', '.join(ours['indices'])} over {d} parameters "
          f"({rows} evaluations, {backend}): largest |flapsweep - SALib| = {worst:.3g}")
    return failures


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("binary")
    ap.add_argument("spec", nargs="?",
                    default=os.path.join(here, "..", "examples", "design-space.toml"))
    ap.add_argument("--n", default="2^10")
    ap.add_argument("--backend", default="cpu")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        failures = []
        for second_order in (False, True):
            failures += check(a.binary, a.spec, a.n, a.backend, second_order, folder)
    if failures:
        sys.exit("SALib disagrees with flapsweep:\n  " + "\n  ".join(failures))


if __name__ == "__main__":
    main()
