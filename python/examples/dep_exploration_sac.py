"""SAC with and without DEP's exploration (somalab.rl, DEP-RL's stochastic switching) on the
muscle arm reaching a point: the same seeds, steps and SAC settings for both, learning curves
as a figure and a CSV (docs/python.md, "DEP as exploration"). A benchmark, not a test.

    scripts/sb3-venv.sh                       # a venv with Stable-Baselines3 (torch)
    target/sb3-venv/bin/python python/examples/dep_exploration_sac.py --seeds 5 --steps 100000

The reward is −‖tip − target‖ per control tick (metres), the target 0.25 m in front of the
shoulder and 0.15 m below it; an episode is 1000 ticks (10 s, `--episode`). The figure plots the median
over seeds of the mean reward per tick of each finished episode, and the range over seeds.
"""

import argparse
import csv
import os

import numpy as np

TARGET = np.array([0.25, 0.0, -0.15])


def make_env(seed, episode):
    from gymnasium.wrappers import TimeLimit

    from somalab.envs import SomaEnv

    env = SomaEnv("muscle_arm")
    tip = [env.probe_names.index(k) for k in ("tip_x", "tip_y", "tip_z")]

    def reward(obs, action, probes):
        return -float(np.linalg.norm(np.asarray(probes)[tip] - TARGET))

    env = TimeLimit(SomaEnv("muscle_arm", reward=reward), max_episode_steps=episode)
    env.reset(seed=seed)
    return env


def train(seed, steps, dep, learning_starts, episode):
    import torch

    torch.set_num_threads(1)  # one core per run; --jobs runs several
    from stable_baselines3 import SAC
    from stable_baselines3.common.monitor import Monitor

    from somalab.rl import DEPExploration, StochSwitch, sb3_with_dep

    env = make_env(seed, episode)
    if dep:
        # DEP-RL's MyoSuite setting of the switch: 4-step interventions at 4·10⁻⁴ per step
        # would hardly act in a short run, so the rate here is 0.01 (one in a hundred steps).
        env = DEPExploration(env, StochSwitch(learning_starts, intervention_length=4,
                                              intervention_proba=0.01,
                                              rng=np.random.RandomState(seed)),
                             params={"kappa": 20, "tau": 8, "buffer_size": 90, "time_dist": 5,
                                     "s4avg": 1, "bias_rate": 0.03})
    env = Monitor(env)
    algo = sb3_with_dep(SAC) if dep else SAC
    model = algo("MlpPolicy", env, learning_starts=learning_starts, buffer_size=steps,
                 seed=seed, verbose=0)
    model.learn(total_timesteps=steps)
    lengths = np.cumsum(env.get_episode_lengths())
    means = np.array(env.get_episode_rewards()) / np.array(env.get_episode_lengths())
    return lengths, means


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--learning-starts", type=int, default=5_000)
    ap.add_argument("--episode", type=int, default=1000, help="control ticks per episode")
    ap.add_argument("--jobs", type=int, default=1, help="runs trained at once, one core each")
    ap.add_argument("--out", default="target/dep-exploration-sac")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    curves = {False: [], True: []}
    runs = [(seed, dep) for seed in range(1, a.seeds + 1) for dep in (False, True)]
    args = [(seed, a.steps, dep, a.learning_starts, a.episode) for seed, dep in runs]
    if a.jobs > 1:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(a.jobs) as pool:
            results = pool.starmap(train, args)
    else:
        results = [train(*x) for x in args]
    for (seed, dep), (ends, means) in zip(runs, results):
        curves[dep].append((ends, means))
        rows += [(seed, int(dep), int(e), float(m)) for e, m in zip(ends, means)]
        print(f"seed {seed} {'SAC + DEP' if dep else 'SAC'}: last episode's mean reward "
              f"{means[-1] if len(means) else float('nan'):.4f} per tick")
    with open(os.path.join(a.out, "curves.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seed", "dep", "step", "mean_reward_per_tick"])
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for dep, colour in ((False, "tab:blue"), (True, "tab:orange")):
        grid = np.linspace(a.episode, a.steps, 50)
        per_seed = np.array([np.interp(grid, e, m, left=np.nan) for e, m in curves[dep] if len(e)])
        if len(per_seed):
            ax.plot(grid, np.nanmedian(per_seed, 0), color=colour, label="SAC + DEP" if dep else "SAC")
            ax.fill_between(grid, np.nanmin(per_seed, 0), np.nanmax(per_seed, 0), color=colour, alpha=0.2)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean reward per tick (−m)")
    ax.set_title(f"muscle arm reaching, {a.seeds} seeds (median, range)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "curves.png"), dpi=120)
    final = {dep: [m[-1] for _, m in curves[dep] if len(m)] for dep in curves}
    print(f"final episode, median over seeds: SAC {np.median(final[False]):.4f}, "
          f"SAC + DEP {np.median(final[True]):.4f} (per tick; closer to 0 is better)")


if __name__ == "__main__":
    main()
