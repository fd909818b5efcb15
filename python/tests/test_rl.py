"""somalab.rl: DEP-RL's three exploration schedules step for step against DEP-RL's own
switching code, and the Gymnasium wrapper that applies them (check_env, a plain loop with a
NumPy policy)."""

import ast
import glob
import importlib.util
import os
import zipfile

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from somalab.envs import SomaEnv
from somalab.rl import DEPExploration, DetSwitch, InitExplore, StochSwitch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def deprl_switching_source():
    """DEP-RL's ``deprl/custom_agents.py``: from an installed deprl, else from its PyPI wheel
    (SOMALAB_DEPRL_WHEEL, or target/deprl-wheel/, where .ci/run downloads it)."""
    spec = importlib.util.find_spec("deprl")
    for where in (spec.submodule_search_locations or []) if spec else []:
        path = os.path.join(where, "custom_agents.py")
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                return f.read()
    wheels = [os.environ.get("SOMALAB_DEPRL_WHEEL", "")] + sorted(
        glob.glob(os.path.join(ROOT, "target", "deprl-wheel", "deprl-*.whl")))
    for w in wheels:
        if w and os.path.exists(w):
            with zipfile.ZipFile(w) as z:
                return z.read("deprl/custom_agents.py").decode("utf-8")
    pytest.skip("SKIPPED LOUDLY: DEP-RL's switching code is not here (pip download --no-deps "
                "deprl==0.3.2 -d target/deprl-wheel)")


def deprl_factory():
    """DEP-RL's ``dep_factory``, its module's imports (torch's DEP, tonic's logger) left out:
    the switching classes only call ``DEP()``, ``logger.log`` and ``np.random.uniform``."""
    tree = ast.parse(deprl_switching_source())
    tree.body = [n for n in tree.body if not isinstance(n, (ast.Import, ast.ImportFrom))]

    class Expl:
        def __init__(self):
            self.intervention_length, self.intervention_proba, self.rl_length = 4, 0.05, 7

        def initialize(self, *a):
            pass

        def step(self, muscle_states, steps):
            return np.array(["dep"])

    class Logger:
        @staticmethod
        def log(*a):
            pass

    ns = {"np": np, "DEP": Expl, "logger": Logger}
    exec(compile(tree, "deprl/custom_agents.py", "exec"), ns)
    return ns["dep_factory"]


class Policy:
    """What DEP-RL's switching classes derive from: an agent whose step is the policy's."""

    class replay:
        steps_before_batches = 30

    def step(self, observations, steps, *rest):
        return np.array(["policy"])


@pytest.mark.parametrize("mix", [1, 2, 3])
def test_the_schedules_are_deprl_s_step_for_step(mix):
    factory = deprl_factory()
    theirs = factory(mix, Policy())()
    ours = {1: InitExplore(30), 2: DetSwitch(30, 4, 7), 3: StochSwitch(30, 4, 0.05)}[mix]
    obs = np.zeros(3)
    np.random.seed(5)
    ref = [theirs.step(obs, t, muscle_states=obs)[0] == "dep" for t in range(3000)]
    np.random.seed(5)
    got = [ours.dep_acts(t) for t in range(3000)]
    assert got == ref
    # Every schedule has DEP for the first 31 steps, and the switching ones hand over later.
    assert all(got[:31]) and (mix == 1) == (not any(got[31:]))


def test_a_fixed_generator_gives_a_fixed_schedule():
    a = StochSwitch(10, 4, 0.05, rng=np.random.RandomState(3))
    b = StochSwitch(10, 4, 0.05, rng=np.random.RandomState(3))
    sa, sb = [a.dep_acts(t) for t in range(2000)], [b.dep_acts(t) for t in range(2000)]
    assert sa == sb
    # Interventions last intervention_length steps and come at about the given rate.
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, sa[11:], 0])))[::2]
    assert set(runs) == {4}
    assert 0.02 < len(runs) / 2000 < 0.08


def test_the_wrapper_is_a_gymnasium_environment():
    env = DEPExploration(SomaEnv("muscle_arm"), StochSwitch(50, 4, 0.01, rng=np.random.RandomState(0)))
    check_env(env, skip_render_check=True)


def test_a_plain_loop_gets_dep_s_actions_at_dep_s_steps_and_the_policy_s_after():
    base = SomaEnv("muscle_arm")
    env = DEPExploration(base, DetSwitch(100, intervention_length=5, rl_length=20))
    obs, _ = env.reset(seed=1)
    n = base.action_space.shape[0]
    policy = np.full(n, 0.25)  # a NumPy policy
    taken, deps = [], []
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(policy)
        taken.append(info["action"])
        deps.append(info["dep"])
        assert base.action_space.contains(info["action"])
    assert all(deps[:101]) and not all(deps[101:]) and any(deps[101:])
    for a, d in zip(taken, deps):
        assert np.array_equal(a, policy) != d  # DEP's actions are its own, never the policy's
    # DEP learned while it acted: its actions differ from step to step.
    assert np.std(np.array(taken[20:100]), axis=0).max() > 1e-3
