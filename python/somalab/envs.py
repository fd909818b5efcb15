"""somalab's bodies as Gymnasium 1.x environments, registered as ``somalab/…`` on import.

Each environment steps one :class:`somalab.Body` at its scenario's control period:
observations are the body's sensors (float64, unbounded), actions its motor commands in
[−1, 1]. The bodies have no task, so the reward is 0 unless a ``reward(obs, action, probes)``
callable is given; ``info`` carries the simulated time and the probes (positions, tensions …).
A simulation that fails ends the episode (``terminated``) with the reason in
``info["failure"]``. With ``render_mode="rgb_array"``, ``render()`` draws the body without a GPU
(somalab's renderer, for every body that draws itself).
"""

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._native import Body, SimulationError

__all__ = ["SomaEnv", "ENVIRONMENTS", "register_all"]

#: id → (scenario whose body it is, or a body kind, episode length in control ticks, about).
ENVIRONMENTS = {
    "somalab/MuscleArm-v0": ("muscle_arm", 1000, "the bare muscle-tendon arm, 9 muscles"),
    "somalab/MuscleArmPendulum-v0": ("dep-pendulum", 1000, "the arm with a pendulum at its tip"),
    "somalab/MuscleArmBottle-v0": ("dep-bottle-horizontal", 1000, "the arm holding a half-filled bottle"),
    "somalab/MuscleArmWheel-v0": ("dep-wheel-parallel", 1000, "the arm's tip joined to a crank wheel"),
    "somalab/MuscleArmBrush-v0": ("dep-wipe", 1000, "the arm with a brush above a table"),
    "somalab/SoftArm-v0": ("dep-soft-arm", 300, "the 4-segment pneumatic soft arm, 3 pressures"),
    "somalab/DevArm-v0": ("dep-dev-arm", 1000, "the developmental planar 2-link arm above a table"),
    "somalab/Oscillators-v0": ("dep-oscillators", 1000, "two damped servo-oscillators"),
}


class SomaEnv(gym.Env):
    """A somalab body as a Gymnasium environment.

    ``SomaEnv(body="dep-pendulum", set=None, params=None, reward=None, sensor_noise=0.0)``:
    ``body`` is a catalog scenario (its body and control period are used) or a body kind
    (``params`` are its keys, ``dt`` its control period); ``set`` applies ``--set``
    assignments to a scenario. ``reset(seed=…)`` builds the body anew from that seed, so a
    seeded episode is reproduced exactly.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, body="muscle_arm", set=None, params=None, reward=None, sensor_noise=0.0,
                 dt=0.01, render_mode=None, width=480, height=360):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: the environments render \"rgb_array\" or nothing")
        if not (np.isfinite(sensor_noise) and sensor_noise >= 0):
            raise ValueError(f"sensor_noise: {sensor_noise}; expected a standard deviation ≥ 0")
        self.render_mode = render_mode
        self._size = (int(width), int(height))
        from . import _native

        kinds = dict(_native.kinds_list("body"))
        if body in kinds:
            if set:
                raise ValueError(f"set: {set!r} applies to a scenario; for the body kind {body!r} give params={{…}}")
            self._body = Body(body, 1, params or {}, dt)
        else:
            if params:
                raise ValueError("params: give body keys through set=[\"body.KEY=VALUE\"] for a scenario")
            sets = [f"{k}={v}" for k, v in set.items()] if isinstance(set, dict) else list(set or [])
            self._body = Body.from_scenario(body, sets)
        self._reward = reward
        self._noise = float(sensor_noise)
        self.dt = self._body.dt
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": round(1.0 / self.dt)}
        if render_mode == "rgb_array":
            self._body.render(16 * 4, 16 * 4)  # fails now, not mid-episode, for a body that cannot draw
        self.sensor_names = [c["name"] for c in self._body.sensors()]
        self.motor_names = [c["name"] for c in self._body.motors()]
        self.probe_names = [c["name"] for c in self._body.probes()]
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(self.sensor_names),), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (len(self.motor_names),), np.float64)
        self._last = np.zeros(len(self.sensor_names))

    @property
    def body(self):
        """The :class:`somalab.Body` being stepped."""
        return self._body

    def _observe(self):
        x = self._body.read_sensors()
        if self._noise > 0:
            x = x + self.np_random.normal(0.0, self._noise, x.shape)
        return x

    def _info(self):
        return {"t": self._body.time, "probes": self._body.read_probes()}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        body_seed = int(self.np_random.integers(0, 2**63 - 1))
        self._body.reset(body_seed)
        self._last = self._observe()
        return self._last.copy(), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action {a}: every command must be finite")
        a = np.clip(a, -1.0, 1.0)
        self._body.set_motors(np.ascontiguousarray(a))
        info = {}
        try:
            self._body.step(self.dt)
        except SimulationError as e:
            info = self._info()
            info["failure"] = str(e)
            return self._last.copy(), 0.0, True, False, info
        obs = self._observe()
        info = self._info()
        reward = 0.0 if self._reward is None else float(self._reward(obs, a, info["probes"]))
        self._last = obs
        return obs, reward, False, False, info


    def render(self):
        """With ``render_mode="rgb_array"``: the body now, ``(height, width, 3)`` uint8, drawn
        without a GPU by somalab's renderer (the camera is fixed at the first frame of an
        episode)."""
        if self.render_mode != "rgb_array":
            return None
        return self._body.render(*self._size)


def register_all():
    """Registers every environment of :data:`ENVIRONMENTS` (again without harm)."""
    for env_id, (body, steps, _) in ENVIRONMENTS.items():
        if env_id in gym.registry:
            continue
        gym.register(id=env_id, entry_point="somalab.envs:SomaEnv",
                     kwargs={"body": body}, max_episode_steps=steps)
