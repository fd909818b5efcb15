"""The DEP-RL drop-in driving one of Gymnasium's MuJoCo bodies, HalfCheetah-v5, with no reward
and no learning other than DEP's: exploration by self-organisation, as DEP-RL uses it.

    pip install "gymnasium[mujoco]"
    python python/examples/deprl_halfcheetah.py [--seconds 100] [--seeds 1 2 3 4 5]

DEP's sensors are the six actuated joint angles (observation[2:8]), one per motor, as DEP-RL
feeds it muscle lengths. Measured for DEP and for uniformly random actions on the same seeds:
the distance the torso travels along x (either direction), and the joint-space coverage, the
mean over the six joints of the share of 20 equal bins across each joint's range that the
joint visits.
"""

import argparse

import gymnasium as gym
import numpy as np

from somalab.deprl import DEP

# A small scan of κ × τ × θ on seed 0 (not among the reported seeds) picked these; DEP-RL's
# default (κ = 10⁴, τ = 80, θ = 60) and ostrich settings travel less than random actions here.
PARAMS = {"kappa": 2, "tau": 8, "time_dist": 1, "buffer_size": 200, "s4avg": 1,
          "bias_rate": 0.002, "normalization": "independent", "q_norm_selector": "l2",
          "regularization": 32, "with_learning": True, "sensor_delay": 1}


def episode(policy, seed, seconds):
    env = gym.make("HalfCheetah-v5", max_episode_steps=None)
    obs, info = env.reset(seed=seed)
    lo, hi = env.unwrapped.model.jnt_range[3:9].T
    steps = int(seconds / env.unwrapped.dt)
    x0 = env.unwrapped.data.qpos[0]
    angles = np.empty((steps, 6))
    act = policy(env)
    for k in range(steps):
        obs, _, terminated, truncated, info = env.step(act(obs))
        angles[k] = obs[2:8]
    distance = abs(env.unwrapped.data.qpos[0] - x0)
    bins = np.clip(((angles - lo) / (hi - lo) * 20).astype(int), 0, 19)
    coverage = np.mean([len(np.unique(bins[:, j])) / 20 for j in range(6)])
    env.close()
    return distance, coverage


def dep_policy(params):
    def make(env):
        dep = DEP()
        dep.initialize(env.observation_space, env.action_space)
        dep.set_params(params)
        return lambda obs: dep.step(obs[2:8])[0]
    return make


def random_policy(seed):
    def make(env):
        env.action_space.seed(seed)
        return lambda obs: env.action_space.sample()
    return make


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=100.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    a = ap.parse_args()
    rows = []
    for seed in a.seeds:
        d, c = episode(dep_policy(PARAMS), seed, a.seconds)
        rd, rc = episode(random_policy(seed), seed, a.seconds)
        rows.append((d, c, rd, rc))
        print(f"seed {seed}: DEP {d:6.1f} m, coverage {c:.3f} | random {rd:6.1f} m, coverage {rc:.3f}")
    r = np.array(rows)
    med = np.median(r, axis=0)
    print(f"median over seeds: DEP {med[0]:.1f} m (coverage {med[1]:.3f}), random {med[2]:.1f} m (coverage {med[3]:.3f})")


if __name__ == "__main__":
    main()
