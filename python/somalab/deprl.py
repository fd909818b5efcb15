"""A drop-in for DEP-RL's DEP controller (``deprl.dep_controller.DEP``): the same method names,
parameter keys, attributes and array shapes, computed by somalab's Rust rule
(``somalab_brains::dep::deprl``, docs/model/dep.md §4.6) in float64 and returned as float32, as
DEP-RL returns them.

    from somalab.deprl import DEP
    dep = DEP()                       # DEP-RL 0.4.0's default agent file (DEP("deprl-0.3.2"): 0.3.2's)
    dep.initialize(env.observation_space, env.action_space)
    dep.set_params({"kappa": 20, "tau": 8, "buffer_size": 90, "time_dist": 5})
    action = dep.step(muscle_lengths)  # (n_env, n_motors), float32
    dep.tau = 12                       # acts from the next step, as in DEP-RL
"""

import collections
import copy
import difflib
import json
import os
import warnings

import numpy as np

from . import _native

__all__ = ["DEP", "DEFAULT_PARAMS", "DEPRL_0_3_2_PARAMS", "OSTRICH_PARAMS"]

#: DEP-RL 0.4.0's ``param_files/default_agents.json`` ``DEP`` entry (the repository's current
#: release; PyPI carries 0.3.2), the default of ``DEP()``.
DEFAULT_PARAMS = {
    "kappa": 100.0,
    "tau": 20,
    "bias_rate": 0.00002,
    "time_dist": 5,
    "normalization": "independent",
    "s4avg": 2,
    "buffer_size": 200,
    "sensor_delay": 1,
    "regularization": 32,
    "with_learning": True,
    "q_norm_selector": "l2",
}

#: DEP-RL 0.3.2's ``DEP`` entry (PyPI's release): ``DEP("deprl-0.3.2")``.
DEPRL_0_3_2_PARAMS = {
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

#: DEP-RL's ``DEP_ostrich`` entry (0.3.2 and 0.4.0 alike).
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

# What the controller reads. Any other key of a DEP-RL parameter file belongs to its agents
# (DEP-MPO's switching: intervention_length, intervention_proba, rl_length, …): kept as an
# attribute, as DEP-RL does, and reported once; a key close to a controller key is a misspelling.
_CONTROLLER_KEYS = ("kappa", "tau", "time_dist", "buffer_size", "s4avg", "bias_rate",
                    "normalization", "q_norm_selector", "regularization", "with_learning")
_AGENT_KEYS = ("sensor_delay", "test_episode_every", "intervention_length",
               "intervention_proba", "rl_length", "mix")
_REPORTED = set()


def _read_params(path):
    """The ``DEP`` entry of a DEP-RL parameter file, JSON or YAML (as its experiments/ holds)."""
    with open(path, "r", encoding="utf-8") as f:
        text = f.read()
    if str(path).endswith((".yaml", ".yml")):
        try:
            import yaml
        except ImportError as e:
            raise ImportError(f"{path}: reading YAML needs PyYAML (pip install pyyaml)") from e
        doc = yaml.safe_load(text)
    else:
        doc = json.loads(text)
    if not isinstance(doc, dict) or "DEP" not in doc:
        raise KeyError(f"{path}: no \"DEP\" entry (DEP-RL's parameter files have one)")
    return doc["DEP"]


class DEP:
    """DEP-RL's DEP controller (Der et al. 2015; Schumacher et al. 2023).

    ``DEP(params_path="default_path")`` loads the ``DEP`` entry of a DEP-RL parameter JSON
    (DEP-RL's defaults without a path). ``initialize(observation_space, action_space)`` takes
    the motor count from the action space; ``step(obs)`` takes ``(n,)`` or ``(n_env, n)``
    observations (one per motor, e.g. muscle lengths) and returns ``(n_env, n)`` actions in
    [−1, 1]. A change of the observations' shape resets the controller, as in DEP-RL.
    """

    def __init__(self, params_path="default_path"):
        builtin = params_path in ("default_path", "deprl-0.3.2")
        if params_path == "default_path":
            params = DEFAULT_PARAMS
        elif params_path == "deprl-0.3.2":
            params = DEPRL_0_3_2_PARAMS
        else:
            params = _read_params(params_path)
        object.__setattr__(self, "_native", None)
        object.__setattr__(self, "params", {})
        self._check(params, report=not builtin, stacklevel=3)
        self.params = copy.deepcopy(dict(params))
        for k, v in self.params.items():
            object.__setattr__(self, k, v)

    @staticmethod
    def _check(params, report=True, stacklevel=4):
        for k in params:
            if k in _CONTROLLER_KEYS:
                continue
            near = difflib.get_close_matches(k, _CONTROLLER_KEYS, n=1, cutoff=0.8)
            if near and k not in _AGENT_KEYS:
                raise KeyError(
                    f"unknown DEP-RL parameter `{k}`; did you mean `{near[0]}`? "
                    f"(the controller reads {', '.join(_CONTROLLER_KEYS)})"
                )
            if report and k not in _REPORTED:
                _REPORTED.add(k)
                warnings.warn(
                    f"DEP-RL parameter `{k}` is for DEP-RL's agents, not the controller: kept as "
                    "an attribute, as DEP-RL keeps it", stacklevel=stacklevel)

    def initialize(self, observation_space, action_space, seed=None):
        """Takes the motor count from ``action_space``; actions are in [−1, 1] (DEP-RL's
        ``action_space``, ``act_scale`` and ``act_high`` are that Box and its ones)."""
        shape = tuple(action_space.shape)
        if len(shape) != 1:
            raise ValueError(f"action_space: expected a 1-D Box, found shape {shape}")
        import gymnasium

        box = gymnasium.spaces.Box(low=-1, high=1, shape=shape)
        object.__setattr__(self, "action_space", box)
        object.__setattr__(self, "act_scale", box.high.copy())
        object.__setattr__(self, "act_high", box.high.copy())
        object.__setattr__(self, "num_sensors", shape[0])
        object.__setattr__(self, "num_motors", shape[0])
        object.__setattr__(self, "n_env", 1)
        object.__setattr__(self, "obs_spec", tuple(observation_space.shape))
        self._apply(self.params, report=False)  # checked (and reported) when they came in

    def set_params(self, param_dict):
        """Sets parameters by DEP-RL's keys and resets the controller."""
        self._apply(param_dict, report=True)

    def _apply(self, param_dict, report):
        self._check(param_dict, report=report)
        for k, v in param_dict.items():
            self.params[k] = v
            object.__setattr__(self, k, v)
        self._reset()

    def _values(self, **change):
        p = {k: change.get(k, getattr(self, k, DEFAULT_PARAMS[k])) for k in _CONTROLLER_KEYS}
        for k in ("tau", "time_dist", "buffer_size"):
            if float(p[k]) != int(p[k]):
                raise ValueError(f"bad value for `{k}`: {p[k]}; expected a whole number of steps")
        return dict(
            kappa=float(p["kappa"]), tau=int(p["tau"]), time_dist=int(p["time_dist"]),
            buffer_size=int(p["buffer_size"]), s4avg=float(p["s4avg"]),
            bias_rate=float(p["bias_rate"]), normalization=str(p["normalization"]),
            q_norm_selector=str(p["q_norm_selector"]),
            regularization=float(p["regularization"]), with_learning=bool(p["with_learning"]))

    def _reset(self, obs_shape=None):
        if not hasattr(self, "num_motors"):
            return  # parameters before initialize(): built there
        if obs_shape:
            object.__setattr__(self, "n_env", obs_shape[0] if len(obs_shape) > 1 else 1)
        object.__setattr__(self, "_native",
                           _native.DepRl(self.num_motors, self.n_env, **self._values()))
        object.__setattr__(self, "_buffer_size_now", int(self.buffer_size))

    def __setattr__(self, name, value):
        # DEP-RL reads its parameters on every step, so an assignment acts from the next one;
        # only the buffer's length waits for a reset (its deque keeps its maxlen), here too.
        if name in _CONTROLLER_KEYS and self._native is not None and name != "buffer_size":
            live = self._values(**{name: value})
            live["buffer_size"] = self._buffer_size_now
            self._native.set_live(**live)
        if name in _CONTROLLER_KEYS or name in _AGENT_KEYS:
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
        y = self._native.step(np.ascontiguousarray(obs))
        return y if self.dtype == np.float64 else y.astype(self.dtype)

    #: The dtype ``step`` returns: float32 as DEP-RL's torch tensors; set ``dep.dtype =
    #: numpy.float64`` for the rule's own float64 values.
    dtype = np.float32

    # DEP-RL's tensors, as arrays --------------------------------------------------------

    @property
    def buffer(self):
        """DEP-RL's ``buffer``: a deque (``maxlen = buffer_size``) of ``[obs_smoothed,
        action]``, oldest first, each ``(n_env, num_motors)`` (a copy)."""
        doc = json.loads(self._native.snapshot())["arrays"]
        obs, act = doc["obs_buffer"], doc["act_buffer"]
        shape = (self.n_env, self.num_motors)
        rows = [[np.asarray(obs["data"][k * obs["cols"]:(k + 1) * obs["cols"]]).reshape(shape),
                 np.asarray(act["data"][k * act["cols"]:(k + 1) * act["cols"]]).reshape(shape)]
                for k in range(obs["rows"])]
        return collections.deque(rows, maxlen=self._buffer_size_now)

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
