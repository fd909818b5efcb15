"""Speed against the Python libraries somalab's package stands in for, measured in the same run
(medians of alternating repeats, and their ratio):

* MiniSom 2.3.6 training against ``somalab.som.MiniSom`` (same data, seed and order);
* DEP-RL 0.3.2's DEP ``step`` (torch) against ``somalab.deprl.DEP.step``, single and batched.

    python python/examples/benchmark.py          # MiniSom part (pip install minisom==2.3.6)
    scripts/deprl-venv.sh && target/deprl-venv/bin/python python/examples/benchmark.py
"""

import time

import numpy as np


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def alternate(a, b, repeats=7):
    """Times a and b alternately; returns (median a, median b)."""
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(median_time(a, 1))
        tb.append(median_time(b, 1))
    return float(np.median(ta)), float(np.median(tb))


def bench_minisom():
    try:
        import minisom
    except ImportError:
        print("MiniSom: skipped (pip install minisom==2.3.6)")
        return
    from somalab.som import MiniSom

    rng = np.random.default_rng(0)
    X = rng.normal(size=(1000, 4))
    for size in (10, 30):
        def ref():
            minisom.MiniSom(size, size, 4, sigma=2.0, random_seed=1).train(X, 5000, random_order=True)

        def ours():
            MiniSom(size, size, 4, sigma=2.0, random_seed=1).train(X, 5000, random_order=True)

        tr, to = alternate(ref, ours, 5)
        print(f"MiniSom train {size}×{size}, 5000 updates: MiniSom {tr * 1e3:.1f} ms, somalab "
              f"{to * 1e3:.1f} ms, ratio {tr / to:.1f}×")


def bench_deprl():
    try:
        import gym
        from deprl.dep_controller import DEP as RefDEP
    except ImportError:
        print("DEP-RL: skipped (deprl is not installed; scripts/deprl-venv.sh makes a venv with it)")
        return
    from somalab.deprl import DEP, OSTRICH_PARAMS

    for n, n_env in ((9, 1), (50, 1), (9, 16)):
        space = gym.spaces.Box(-1, 1, (n,))
        obs = np.random.default_rng(1).uniform(-0.3, 0.3, (500, n_env, n)).astype(np.float32)
        if n_env == 1:
            obs = obs[:, 0]

        def run(dep):
            def go():
                dep.initialize(space, space)
                dep.set_params(dict(OSTRICH_PARAMS))
                for o in obs:
                    dep.step(o)
            return go

        tr, to = alternate(run(RefDEP()), run(DEP()), 5)
        print(f"DEP-RL step, {n} motors × {n_env} env(s): deprl {tr / len(obs) * 1e6:.0f} µs, "
              f"somalab {to / len(obs) * 1e6:.1f} µs, ratio {tr / to:.0f}×")


if __name__ == "__main__":
    bench_minisom()
    bench_deprl()
