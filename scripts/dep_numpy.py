#!/usr/bin/env python3
"""The DEP tick in NumPy, the reference `somalab bench dep` times somalab's tick against.

The same rule as somalab's `Dep` with `DepConfig::canonical` (docs/model/dep.md §2.2): delay
copies x = [s_t; s_{t-d}], from tick θ+1 on χ = x_t − x_{t−1}, v = x_{t−θ} − x_{t−θ−1},
μ = M χ with M = [I, −I], C ← C + (μ vᵀ − C)/τ, per-neuron normalisation
Ĉ = κ C / (‖C_i‖ + ε), y = tanh(Ĉ x). Written as a NumPy user would (whole-array operations).

Prints one JSON line: the median seconds per tick over --reps runs of --iters ticks (inputs
made before the clock starts, as somalab's bench does), and the
motor outputs after --check ticks from a fresh start on the input s_t[j] = sin((t + j) · 0.01),
so the caller can confirm the two compute the same thing.

Usage: python dep_numpy.py [--sensors 300] [--delay 50] [--theta 8] [--tau 100] [--kappa 0.5]
                           [--reps 5] [--iters 200] [--check 300] [--serve]
"""

import argparse
import json
import statistics
import sys
import time

import numpy as np


class NumpyDep:
    def __init__(self, n_raw, delay, theta, tau, kappa, eps=1e-12):
        self.n_raw, self.delay, self.theta = n_raw, delay, theta
        self.n_s = 2 * n_raw if delay > 0 else n_raw
        self.u, self.kappa, self.eps = 1.0 / tau, kappa, eps
        self.C = np.zeros((n_raw, self.n_s))
        self.shist = None  # raw sensors, newest first
        self.xhist = None  # inputs with delay copies, newest first
        self.t = 0

    def step(self, s):
        if self.t == 0:
            self.shist = np.tile(s, (self.delay + 1, 1))
            self.xhist = None
        else:
            self.shist = np.roll(self.shist, 1, axis=0)
            self.shist[0] = s
        x = np.concatenate([s, self.shist[min(self.delay, self.t)]]) if self.delay > 0 else s.copy()
        if self.xhist is None:
            self.xhist = np.tile(x, (self.theta + 2, 1))
        else:
            self.xhist = np.roll(self.xhist, 1, axis=0)
            self.xhist[0] = x
        if self.t >= self.theta + 1:
            chi = self.xhist[0] - self.xhist[1]
            v = self.xhist[self.theta] - self.xhist[self.theta + 1]
            mu = chi[: self.n_raw] - chi[self.n_raw:] if self.delay > 0 else chi
            self.C += self.u * (np.outer(mu, v) - self.C)
        norms = np.sqrt(np.einsum("ij,ij->i", self.C, self.C))
        c_hat = (self.kappa / (norms + self.eps))[:, None] * self.C
        self.t += 1
        return np.tanh(c_hat @ x)


def inputs(n, t):
    return np.sin((t + np.arange(n)) * 0.01)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sensors", type=int, default=300, help="raw sensors (= motors)")
    ap.add_argument("--delay", type=int, default=50, help="delay copies' lag in ticks (0 = none)")
    ap.add_argument("--theta", type=int, default=8)
    ap.add_argument("--tau", type=int, default=100)
    ap.add_argument("--kappa", type=float, default=0.5)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--iters", type=int, default=200)
    ap.add_argument("--check", type=int, default=300)
    ap.add_argument("--serve", action="store_true",
                    help="print the check line, then for each line N read from stdin run N/4 ticks "
                         "untimed, time N ticks and print their seconds per tick, until stdin closes (so that a caller "
                         "can interleave its own timings with these)")
    a = ap.parse_args()

    dep = NumpyDep(a.sensors, a.delay, a.theta, a.tau, a.kappa)
    for t in range(a.check):
        y = dep.step(inputs(a.sensors, t))
    check = y.tolist()

    timed = NumpyDep(a.sensors, a.delay, a.theta, a.tau, a.kappa)
    # The inputs are made before the clock starts: the time is the tick's alone.
    ticks = min(a.reps * a.iters, 4096)
    table = [inputs(a.sensors, t) for t in range(ticks)]
    t = 0
    if a.serve:
        print(json.dumps({"numpy": np.__version__, "n_s": dep.n_s, "n_m": a.sensors,
                          "check_ticks": a.check, "y": check}), flush=True)
        for line in sys.stdin:
            n = int(line)
            # A quarter as many untimed first: the caller's run has just filled the caches.
            for _ in range(n // 4):
                timed.step(table[t % ticks])
                t += 1
            start = time.perf_counter()
            for _ in range(n):
                timed.step(table[t % ticks])
                t += 1
            print(json.dumps({"s": (time.perf_counter() - start) / n}), flush=True)
        return
    samples = []
    for _ in range(a.reps):
        start = time.perf_counter()
        for _ in range(a.iters):
            timed.step(table[t % ticks])
            t += 1
        samples.append((time.perf_counter() - start) / a.iters)
    print(json.dumps({
        "median_s": statistics.median(samples),
        "numpy": np.__version__,
        "n_s": dep.n_s,
        "n_m": a.sensors,
        "check_ticks": a.check,
        "y": check,
    }))


if __name__ == "__main__":
    main()
