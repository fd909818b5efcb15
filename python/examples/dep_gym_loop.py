"""DEP driving a somalab body through Gymnasium: the muscle arm with its pendulum, DEP at
κ = 0.225 from C = 0 with delay copies 0.45 s back (the flagship's brain), against the same body
with the motors at rest. Both get the flagship's push of the bob at 0.5 s and its sensor noise
(σ = 1e-4).

    python python/examples/dep_gym_loop.py

It prints the bob's RMS excursion from its mean over the last 10 s of a 60 s episode: DEP pilots
the arm into a swing that the resting arm does not make.
"""

import gymnasium as gym
import numpy as np

import somalab


def bob_rms(env, act, seconds=60.0, seed=1):
    obs, info = env.reset(seed=seed)
    names = env.unwrapped.probe_names
    ix, iy = names.index("bob_x"), names.index("bob_y")
    steps = int(seconds / env.unwrapped.dt)
    path = []
    for k in range(steps):
        if k == int(0.5 / env.unwrapped.dt):
            env.unwrapped.body.push("bob", [3.0, 1.0, 0.0], 0.1)
        obs, _, terminated, _, info = env.step(act(obs))
        path.append(info["probes"][[ix, iy]])
        if terminated:
            raise RuntimeError(info["failure"])
    tail = np.array(path[-int(10.0 / env.unwrapped.dt):])
    return float(np.sqrt(np.mean(np.sum((tail - tail.mean(axis=0)) ** 2, axis=1))))


def main():
    env = gym.make("somalab/MuscleArmPendulum-v0", max_episode_steps=None, sensor_noise=1e-4)
    brain = somalab.Brain.from_scenario("dep-pendulum")  # DEP, κ = 0.225, τ = 1 s, from C = 0
    dep = bob_rms(env, lambda x: brain.step(x))
    R = brain.inspect("C_hat") @ brain.inspect("M").T
    rest = bob_rms(env, lambda x: np.zeros(env.action_space.shape))
    print(f"bob RMS excursion over the last 10 s: DEP {100 * dep:.1f} cm, motors at rest {100 * rest:.1f} cm")
    ev = np.linalg.eigvals(R)
    print(f"leading eigenvalues of R = Ĉ Mᵀ: {np.round(ev[np.argsort(-abs(ev))][:2], 3)}")


if __name__ == "__main__":
    main()
