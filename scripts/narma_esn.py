#!/usr/bin/env python3
"""An echo state network (reservoirpy) on the series of a `mass-spring-filter` run.

Usage:
    python3 -m venv .venv-esn && .venv-esn/bin/pip install reservoirpy numpy
    somalab run mass-spring-filter --out runs/msf
    .venv-esn/bin/python scripts/narma_esn.py runs/msf [--seeds 5]

The run's `series.csv` holds the input u, the NARMA-2 and NARMA-10 targets and the phase of each
step (washout, train, test). The ESN gets the same input, as many units as the network has springs
(its readout has the body readout's size), a ridge readout fitted on the same train rows and
scored on the same test rows. Spectral radius, leak rate and input scaling are chosen from a small
grid on the last fifth of the train rows (never on the test rows); the test NRMSE is the median
over `--seeds` reservoir draws. Prints one line per target with the body's numbers beside.
"""

import argparse
import csv
import json
import os
import sys

import numpy as np

try:
    from reservoirpy.nodes import Reservoir, Ridge
except ImportError:
    sys.exit("reservoirpy is not installed: pip install reservoirpy numpy (see this file's docstring)")


def nrmse(pred, target):
    return float(np.sqrt(np.mean((pred - target) ** 2) / np.var(target)))


def states(u, units, sr, lr, scaling, seed):
    res = Reservoir(units=units, sr=sr, lr=lr, input_scaling=scaling, seed=seed)
    return res.run(u.reshape(-1, 1))


def fit_score(x, y, fit_rows, score_rows, ridge):
    readout = Ridge(ridge=ridge)
    readout.fit(x[fit_rows], y[fit_rows].reshape(-1, 1))
    pred = readout.run(x[score_rows]).ravel()
    return nrmse(pred, y[score_rows])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--seeds", type=int, default=5, help="reservoir draws (default 5)")
    ap.add_argument("--ridge", type=float, default=1e-6)
    a = ap.parse_args()
    with open(os.path.join(a.run_dir, "series.csv")) as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(a.run_dir, "metrics.json")) as f:
        metrics = json.load(f)
    units = int(metrics["network"]["springs"]["value"])
    u = np.array([float(r["u"]) for r in rows])
    phase = np.array([r["phase"] for r in rows])
    train = np.flatnonzero(phase == "train")
    test = np.flatnonzero(phase == "test")
    cut = train[: int(0.8 * len(train))], train[int(0.8 * len(train)) :]
    grid = [(sr, lr, sc) for sr in (0.5, 0.9, 1.2) for lr in (0.3, 1.0) for sc in (0.5, 1.0, 2.0)]
    print(f"ESN: {units} units (the network's springs), {len(train)} train rows, {len(test)} test rows, {a.seeds} draws")
    for name in ("narma2", "narma10"):
        y = np.array([float(r[name]) for r in rows])
        scores = []
        for seed in range(1, a.seeds + 1):
            cache = {g: states(u, units, *g, seed) for g in grid}
            best = min(grid, key=lambda g: fit_score(cache[g], y, cut[0], cut[1], a.ridge))
            scores.append(fit_score(cache[best], y, train, test, a.ridge))
        body = metrics[name]
        print(
            f"{name}: ESN test NRMSE median {np.median(scores):.3f} (min {min(scores):.3f}, max {max(scores):.3f}); "
            f"mass-spring body {body['nrmse_body']['value']:.3f}, delay line {body['nrmse_delay_line']['value']:.3f}, "
            f"raw input {body['nrmse_input']['value']:.3f}"
        )


if __name__ == "__main__":
    main()
