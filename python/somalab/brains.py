"""DEP as a Python class over the Rust brain (docs/model/dep.md)."""

import numpy as np

from ._native import Brain


class DEP(Brain):
    """Differential extrinsic plasticity (Der & Martius 2017, Eqs. 1–9; docs/model/dep.md §2.2).

    ``DEP(n_sensors, n_motors=None, *, dt=0.01, seed=1, **params)`` takes every key of
    ``somalab.params("brain", "dep")`` (``kappa``, ``tau``, ``time_dist``, ``delay``,
    ``normalization``, ``velocity_norm``, ``bias_rate``, ``mode`` …, times in seconds), and
    LpzRobots' and DEP-RL's spellings of them. ``step(x)`` learns from the newest sensors and
    returns ``y = tanh(Ĉ x + h)``; ``run(X)`` does so for every row.
    """

    def __new__(cls, n_sensors, n_motors=None, *, dt=0.01, seed=1, **params):
        return super().__new__(cls, "dep", n_sensors, n_motors, dt, seed, params)

    def __init__(self, *args, **kwargs):
        pass

    @property
    def C(self):
        """The learned matrix C, ``(n_motors, n_inputs)``."""
        return self.inspect("C")

    @property
    def C_hat(self):
        """The acting, normalised matrix Ĉ."""
        return self.inspect("C_hat")

    @property
    def M(self):
        """The inverse model M = [m_sign·I, −I] (zero columns for sensors without a motor)."""
        return self.inspect("M")

    @property
    def h(self):
        """The bias vector h."""
        return self.inspect("h")

    @property
    def kappa(self):
        """The gain κ; setting it acts from the next step."""
        return self.get_param("kappa")

    @kappa.setter
    def kappa(self, value):
        self.set_param("kappa", float(value))

    def response(self):
        """R = Ĉ Mᵀ, the linear response in motor space (paper §2.5)."""
        return self.C_hat @ self.M.T

    def eigenvalues(self):
        """The eigenvalues of R = Ĉ Mᵀ, as complex numbers sorted by falling modulus."""
        ev = np.linalg.eigvals(self.response())
        return ev[np.argsort(-np.abs(ev), kind="stable")]
