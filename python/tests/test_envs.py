"""Every somalab environment passes Gymnasium's checker, and a seeded episode is reproduced."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import somalab
from somalab.envs import ENVIRONMENTS, SomaEnv


@pytest.mark.parametrize("env_id", sorted(ENVIRONMENTS))
def test_check_env_passes(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    body = env.unwrapped.body
    assert env.observation_space.shape == (body.n_sensors,)
    assert env.action_space.shape == (body.n_motors,)
    assert env.spec.max_episode_steps == ENVIRONMENTS[env_id][1]


@pytest.mark.parametrize("env_id", ["somalab/MuscleArmPendulum-v0", "somalab/SoftArm-v0",
                                    "somalab/DevArm-v0", "somalab/Oscillators-v0"])
def test_a_seeded_episode_is_reproduced_exactly(env_id):
    def episode(seed):
        env = gym.make(env_id, sensor_noise=1e-3)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(5)
        out = [obs]
        for _ in range(40):
            obs, _, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
            assert not term and not trunc
            out.append(obs)
        return np.array(out), info["t"]

    a, t = episode(11)
    b, _ = episode(11)
    c, _ = episode(12)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)  # the sensor noise is drawn from the seed
    assert t == pytest.approx(40 * gym.make(env_id).unwrapped.dt)


def test_the_body_moves_under_commands_and_time_advances_by_dt():
    env = gym.make("somalab/Oscillators-v0")
    obs0, info = env.reset(seed=1)
    assert info["t"] == 0.0
    for _ in range(50):
        obs, reward, *_ , info = env.step(np.ones(env.action_space.shape))
    # Servo-oscillators pulled towards +1 move their positions away from rest.
    assert np.all(obs > obs0 + 1e-3)
    assert reward == 0.0
    assert info["t"] == pytest.approx(0.5)


def test_a_reward_callable_sees_observations_actions_and_probes():
    seen = {}

    def reward(obs, action, probes):
        seen["shapes"] = (obs.shape, action.shape, probes.shape)
        return float(-np.sum(action ** 2))

    env = SomaEnv("dep-pendulum", reward=reward)
    env.reset(seed=0)
    _, r, *_ = env.step(np.full(9, 0.5))
    assert r == pytest.approx(-9 * 0.25)
    assert seen["shapes"] == ((9,), (9,), (len(env.probe_names),))


@pytest.mark.parametrize("env_id", sorted(ENVIRONMENTS))
def test_rgb_array_frames_show_the_moving_body(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=320, height=240)
    check_env(env.unwrapped)
    env.reset(seed=1)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    assert (first < 200).any()  # something is drawn on the white background
    for _ in range(60):
        env.step(np.full(env.action_space.shape, 0.8))
    assert not np.array_equal(env.render(), first)  # the arm moved, the camera did not


def test_environment_errors_are_clear():
    with pytest.raises(ValueError, match="render_mode"):
        SomaEnv("dep-pendulum", render_mode="human")
    with pytest.raises(somalab.SomalabError, match="does not draw itself"):
        SomaEnv("kinematic_arm", render_mode="rgb_array")
    with pytest.raises(somalab.SomalabError, match="scenario"):
        SomaEnv("dep-pendullum")
    env = SomaEnv("dep-oscillators")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
