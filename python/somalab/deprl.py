"""A drop-in for DEP-RL's DEP controller (``deprl.dep_controller.DEP``, DEP-RL 0.3): the same
method names, parameter keys and array shapes, computed by somalab's Rust rule
(``somalab_brains::dep::deprl``, docs/model/dep.md §4.6) in float64.

    from somalab.deprl import DEP
    dep = DEP()                       # DEP-RL's default parameters
    dep.initialize(env.observation_space, env.action_space)
    dep.set_params({"kappa": 20, "tau": 8, "buffer_size": 90, "time_dist": 5})
    action = dep.step(muscle_lengths)  # (n_env, n_motors)
"""

import copy
import difflib
import json
import os

import numpy as np

from . import _native

__all__ = ["DEP", "DEFAULT_PARAMS", "OSTRICH_PARAMS"]

#: DEP-RL 0.3's ``param_files/default_agents.json`` ``DEP`` entry.
DEFAULT_PARAMS = {
    "kappa": 10000,
    "tau": 80,
    "bias_rate": 0.00002,
    "time_dist": 60,
    "normalization": "independent",
    "s4avg": 6,
    "buffer_size": 600,
    "sensor_delay": 1,
    "regularization": 32,
    "with_learning": True,
    "q_norm_selector": "l2",
}

#: DEP-RL 0.3's ``DEP_ostrich`` entry.
OSTRICH_PARAMS = {
    "test_episode_every": 3,
    "kappa": 20,
    "tau": 8,
    "buffer_size": 90,
    "bias_rate": 0.03,
    "s4avg": 1,
    "time_dist": 5,
    "normalization": "independent",
    "sensor_delay": 1,
    "regularization": 32,
    "with_learning": True,
    "q_norm_selector": "l2",
    "intervention_length": 4,
    "intervention_proba": 0.0004,
}

# What the controller reads; the rest belong to DEP-RL's agent (DEP-MPO) and are kept as
# attributes only, as DEP-RL does.
_CONTROLLER_KEYS = ("kappa", "tau", "time_dist", "buffer_size", "s4avg", "bias_rate",
                    "normalization", "q_norm_selector", "regularization", "with_learning")
_AGENT_KEYS = ("sensor_delay", "test_episode_every", "intervention_length",
               "intervention_proba")
_KNOWN = _CONTROLLER_KEYS + _AGENT_KEYS


class DEP:
    """DEP-RL's DEP controller (Der et al. 2015; Schumacher et al. 2023).

    ``DEP(params_path="default_path")`` loads the ``DEP`` entry of a DEP-RL parameter JSON
    (DEP-RL's defaults without a path). ``initialize(observation_space, action_space)`` takes
    the motor count from the action space; ``step(obs)`` takes ``(n,)`` or ``(n_env, n)``
    observations (one per motor, e.g. muscle lengths) and returns ``(n_env, n)`` actions in
    [−1, 1]. A change of the observations' shape resets the controller, as in DEP-RL.
    """

    def __init__(self, params_path="default_path"):
        if params_path == "default_path":
            params = DEFAULT_PARAMS
        else:
            with open(params_path, "r") as f:
                doc = json.load(f)
            if "DEP" not in doc:
                raise KeyError(f"{params_path}: no \"DEP\" entry (DEP-RL's parameter files have one)")
            params = doc["DEP"]
        object.__setattr__(self, "_native", None)
        object.__setattr__(self, "params", {})
        self._check(params)
        self.params = copy.deepcopy(dict(params))
        for k, v in self.params.items():
            object.__setattr__(self, k, v)

    @staticmethod
    def _check(params):
        for k in params:
            if k not in _KNOWN:
                near = difflib.get_close_matches(k, _KNOWN, n=1)
                hint = f"; did you mean `{near[0]}`?" if near else ""
                raise KeyError(
                    f"unknown DEP-RL parameter `{k}`{hint} (known: {', '.join(_KNOWN)})"
                )

    def initialize(self, observation_space, action_space, seed=None):
        """Takes the motor count from ``action_space`` (actions are scaled to [−1, 1])."""
        shape = tuple(action_space.shape)
        if len(shape) != 1:
            raise ValueError(f"action_space: expected a 1-D Box, found shape {shape}")
        object.__setattr__(self, "num_sensors", shape[0])
        object.__setattr__(self, "num_motors", shape[0])
        object.__setattr__(self, "n_env", 1)
        object.__setattr__(self, "obs_spec", tuple(observation_space.shape))
        self.set_params(self.params)

    def set_params(self, param_dict):
        """Sets parameters by DEP-RL's keys and resets the controller."""
        self._check(param_dict)
        for k, v in param_dict.items():
            self.params[k] = v
            object.__setattr__(self, k, v)
        self._reset()

    def _reset(self, obs_shape=None):
        if not hasattr(self, "num_motors"):
            return  # parameters before initialize(): built there
        if obs_shape:
            object.__setattr__(self, "n_env", obs_shape[0] if len(obs_shape) > 1 else 1)
        p = {k: getattr(self, k) for k in _CONTROLLER_KEYS}
        for k in ("tau", "time_dist", "buffer_size"):
            if float(p[k]) != int(p[k]):
                raise ValueError(f"bad value for `{k}`: {p[k]}; expected a whole number of steps")
        object.__setattr__(self, "_native", _native.DepRl(
            self.num_motors, self.n_env,
            kappa=float(p["kappa"]), tau=int(p["tau"]), time_dist=int(p["time_dist"]),
            buffer_size=int(p["buffer_size"]), s4avg=float(p["s4avg"]),
            bias_rate=float(p["bias_rate"]), normalization=str(p["normalization"]),
            q_norm_selector=str(p["q_norm_selector"]),
            regularization=float(p["regularization"]), with_learning=bool(p["with_learning"]),
        ))

    def __setattr__(self, name, value):
        # DEP-RL reads these on every step; so does the drop-in.
        if name == "kappa" and self._native is not None:
            self._native.set_kappa(float(value))
        elif name == "with_learning" and self._native is not None:
            self._native.set_learning(bool(value))
        elif name in _CONTROLLER_KEYS and self._native is not None:
            raise AttributeError(
                f"`{name}` shapes the controller's buffers: change it with set_params({{'{name}': …}})"
            )
        if name in _KNOWN:
            self.params[name] = value
        object.__setattr__(self, name, value)

    def step(self, observations, steps=None):
        """One step; returns actions of shape ``(n_env, num_motors)``."""
        if self._native is None:
            raise RuntimeError("call initialize(observation_space, action_space) before step()")
        obs = np.asarray(observations, dtype=np.float64)
        if obs.shape != self.obs_spec:
            object.__setattr__(self, "obs_spec", obs.shape)
            self._reset(obs.shape)
        if obs.ndim == 1:
            obs = obs[None, :]
        if obs.ndim != 2 or obs.shape[1] != self.num_motors:
            raise ValueError(
                f"observations of shape {obs.shape}: DEP takes one value per motor, "
                f"(n_env, {self.num_motors})"
            )
        return self._native.step(np.ascontiguousarray(obs))

    # DEP-RL's tensors, as arrays --------------------------------------------------------

    def _shaped(self, flat, *tail):
        return flat.reshape(self.n_env, *tail)

    @property
    def C(self):
        """The controller matrix, ``(n_env, num_motors, num_sensors)``."""
        return self._shaped(self._native.c(), self.num_motors, self.num_sensors)

    @property
    def C_norm(self):
        """The normalised controller matrix."""
        return self._shaped(self._native.c_norm(), self.num_motors, self.num_sensors)

    @property
    def M(self):
        """The model matrix, −I for every environment."""
        return np.broadcast_to(-np.eye(self.num_motors, self.num_sensors),
                               (self.n_env, self.num_motors, self.num_sensors))

    @property
    def Cb(self):
        """The biases, ``(n_env, num_motors)``."""
        return self._shaped(self._native.cb(), self.num_motors)

    @property
    def obs_smoothed(self):
        """The smoothed observation, ``(n_env, num_sensors)``."""
        return self._shaped(self._native.smoothed(), self.num_sensors)

    @property
    def t(self):
        """Steps since the last reset."""
        return self._native.t

    # snapshots --------------------------------------------------------------------------

    def save(self, path):
        """Writes the whole state (matrices, biases, buffer, step count) and the parameters to
        a versioned, checksummed JSON snapshot, atomically."""
        doc = {"params": self.params, "obs_spec": list(self.obs_spec),
               "state": json.loads(self._native.snapshot())}
        tmp = f"{path}.partial-{os.getpid()}"
        with open(tmp, "w") as f:
            json.dump(doc, f)
        os.replace(tmp, path)

    def load(self, path):
        """Restores a state written by ``save``, parameters included."""
        with open(path) as f:
            doc = json.load(f)
        self.set_params(doc["params"])
        object.__setattr__(self, "obs_spec", tuple(doc["obs_spec"]))
        if len(self.obs_spec) > 1:
            self._reset(self.obs_spec)
        self._native.restore(json.dumps(doc["state"]))
