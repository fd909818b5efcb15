"""somalab.rl with Stable-Baselines3: SAC collecting through DEP's stochastic switching stores
DEP's actions at DEP's steps and the policy's at the others, and trains. SB3 pulls torch, so
this runs in its own venv (scripts/sb3-venv.sh) and is skipped, saying so, where SB3 is absent."""

import numpy as np
import pytest

sb3 = pytest.importorskip(
    "stable_baselines3",
    reason="SKIPPED LOUDLY: Stable-Baselines3 (with torch) is not installed here; "
           "scripts/sb3-venv.sh makes a venv with it and runs this test")

from somalab.envs import SomaEnv  # noqa: E402
from somalab.rl import DEPExploration, StochSwitch, sb3_with_dep  # noqa: E402


def test_sac_with_dep_exploration_stores_the_actions_taken_and_trains():
    def reward(obs, action, probes):
        return -float(np.sum(np.square(action)))  # any reward: the test is about collection

    env = DEPExploration(SomaEnv("muscle_arm", reward=reward),
                         StochSwitch(steps_before=200, intervention_length=4,
                                     intervention_proba=0.05, rng=np.random.RandomState(0)))
    taken = []
    step = env.step

    def recording(action):
        out = step(action)
        taken.append((out[4]["action"].copy(), out[4]["dep"]))
        return out

    env.step = recording
    model = sb3_with_dep(sb3.SAC)("MlpPolicy", env, learning_starts=150, train_freq=20, buffer_size=5000,
                                  gradient_steps=4, batch_size=64, seed=0, verbose=0)
    model.learn(total_timesteps=600)
    stored = model.replay_buffer.actions[: model.replay_buffer.pos, 0]
    assert len(stored) == len(taken) == 600
    for (action, dep), row in zip(taken, stored):
        assert np.allclose(row, model.policy.scale_action(action), atol=1e-6)
    deps = [d for _, d in taken]
    assert all(deps[:200]) and 0 < sum(deps[200:]) < 400
    assert model.num_timesteps == 600 and model._n_updates > 0
