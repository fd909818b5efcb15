"""DEP as the exploration of a reinforcement learner, for any RL library (Schumacher et al.
2023, "DEP-RL"; docs/python.md, "DEP as exploration").

DEP drives the body for stretches of the training and the policy for the rest, so that the
replay buffer fills with self-organised, correlated motion. The three schedules are DEP-RL's
(``deprl.custom_agents.dep_factory``: 1 ``InitExploreDEP``, 2 ``DetSwitchDep``, 3
``StochSwitchDep``), step for step, with DEP-RL's ``intervention_length``,
``intervention_proba`` and ``rl_length``; DEP is stepped on every training step (it keeps
learning while the policy acts), as in DEP-RL.

    env = DEPExploration(gym.make("somalab/MuscleArm-v0"), StochSwitch(steps_before=10_000))
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(policy(obs))
    buffer.add(obs, info["action"], ...)   # the action the body received: DEP's or the policy's

No torch is needed; ``sb3_with_dep`` makes a Stable-Baselines3 off-policy algorithm (SAC, TD3)
collect with the schedule.
"""

import gymnasium as gym
import numpy as np

from .deprl import DEP

__all__ = ["InitExplore", "DetSwitch", "StochSwitch", "DEPExploration", "sb3_with_dep"]


class InitExplore:
    """DEP acts for the first ``steps_before`` training steps (DEP-RL's ``steps <=
    replay.steps_before_batches``), the policy after."""

    def __init__(self, steps_before):
        self.steps_before = steps_before

    def dep_acts(self, steps, greedy=False):
        """Whether DEP's action is taken at training step ``steps`` (DEP-RL's count, from 0)."""
        return steps <= self.steps_before


class DetSwitch(InitExplore):
    """After ``steps_before``, the policy for ``rl_length`` steps, then DEP for
    ``intervention_length``, and so on (DEP-RL's ``DetSwitchDep``, its counter included)."""

    def __init__(self, steps_before, intervention_length=4, rl_length=100):
        super().__init__(steps_before)
        self.intervention_length = intervention_length
        self.rl_length = rl_length
        self.switch = 0
        self.since_switch = 1

    def dep_acts(self, steps, greedy=False):
        if steps <= self.steps_before:
            return True
        if self.switch and not self.since_switch % self.intervention_length:
            self.switch, self.since_switch = 0, 1
        if not self.switch and not self.since_switch % self.rl_length:
            self.switch, self.since_switch = 1, 1
        self.since_switch += 1
        return bool(self.switch)


class StochSwitch(InitExplore):
    """After ``steps_before``, at each policy step DEP takes over with probability
    ``intervention_proba`` for ``intervention_length`` steps (DEP-RL's ``StochSwitchDep``,
    the paper's schedule; the policy starts). ``rng`` draws the switches: DEP-RL uses NumPy's
    global generator, ``np.random``; pass a ``np.random.RandomState`` for a fixed sequence."""

    def __init__(self, steps_before, intervention_length=4, intervention_proba=0.0004, rng=None):
        super().__init__(steps_before)
        self.intervention_length = intervention_length
        self.intervention_proba = intervention_proba
        self.rng = np.random if rng is None else rng
        self.since_switch = 500

    def dep_acts(self, steps, greedy=False):
        if steps > self.steps_before:
            if greedy:
                return False
            if self.since_switch > self.intervention_length:
                if self.rng.uniform() < self.intervention_proba:
                    self.since_switch = 0
                self.since_switch += 1
                return False
        self.since_switch += 1
        return True


class DEPExploration(gym.Wrapper):
    """A Gymnasium environment whose actions are DEP's at the schedule's DEP steps.

    ``DEPExploration(env, schedule, params=None, sensors=None)``: ``params`` are DEP-RL
    parameters for the DEP (``somalab.deprl.DEP``; default DEP-RL 0.4.0's), ``sensors(obs)``
    gives the one value per motor DEP learns from (default: the first ``n_motors`` entries of
    the observation). ``step(action)`` takes the policy's action; at DEP's steps it is replaced
    by DEP's, mapped from [−1, 1] onto the action space. ``info["action"]`` is the action taken
    and ``info["dep"]`` whether it was DEP's; store those in the replay buffer. Steps are
    counted over the wrapper's life (DEP-RL's global step count), not per episode; DEP keeps
    its state across episodes, as in DEP-RL.
    """

    def __init__(self, env, schedule, params=None, sensors=None):
        super().__init__(env)
        space = env.action_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"action_space: DEP needs a 1-D Box, found {space}")
        if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
            raise ValueError("action_space: DEP's actions in [−1, 1] need finite bounds to map onto")
        self.schedule = schedule
        self.sensors = sensors or (lambda obs: np.asarray(obs, dtype=np.float64).ravel()[: space.shape[0]])
        self.dep = DEP()
        if params:
            self.dep.set_params(params)
        box = gym.spaces.Box(-1, 1, space.shape)
        self.dep.initialize(box, box)
        self.steps = 0
        self._obs = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs
        return obs, info

    def step(self, action):
        space = self.env.action_space
        y = self.dep.step(self.sensors(self._obs))[0].astype(np.float64)
        # DEP-RL's trainer hands the agent its step count before counting the step.
        dep = self.schedule.dep_acts(self.steps)
        self.steps += 1
        if dep:
            action = (space.low + (y + 1.0) * 0.5 * (space.high - space.low)).astype(space.dtype)
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._obs = obs
        info = dict(info, action=np.array(action, dtype=space.dtype), dep=dep)
        return obs, reward, terminated, truncated, info


def sb3_with_dep(algorithm):
    """A Stable-Baselines3 off-policy ``algorithm`` class (``SAC``, ``TD3``) that collects
    through a :class:`DEPExploration` environment: at DEP's steps its replay buffer stores DEP's
    action instead of the policy's. Use it as the class itself, on a ``DEPExploration`` env:
    ``sb3_with_dep(SAC)("MlpPolicy", DEPExploration(env, StochSwitch(10_000)))``."""

    class WithDEP(algorithm):
        def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):
            # The taken action, scaled as SB3 stores actions ([−1, 1] for squashed policies).
            for k, info in enumerate(infos):
                if info.get("dep"):
                    buffer_action[k] = self.policy.scale_action(info["action"])
            super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    WithDEP.__name__ = f"{algorithm.__name__}WithDEP"
    return WithDEP
