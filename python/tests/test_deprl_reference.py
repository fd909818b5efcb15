"""somalab.deprl.DEP against DEP-RL's own controller (``deprl`` 0.3.2, torch float32), step for
step on the flagship's recorded muscle sensors, for one and three environments and three
parameter sets. DEP-RL needs Python < 3.12 and torch, so this test runs in its own venv
(``scripts/deprl-venv.sh``) and is skipped, saying so, where ``deprl`` is missing.

The tolerance is a first-order bound on float32 rounding, propagated through DEP-RL's operations
with the values of the float64 run (u = 2⁻²⁴): the smoothing recursion, the differences χ and v,
the window sum, the normalisation, C x, the q norm, κ and the bias, and tanh by the mean value
theorem. Each step's bound is checked element by element; the bound is also required to be small
(a median below 1e-3, 95 % of steps below 1e-2), so that a wrong operation, whose error is of order 0.1, cannot pass.
"""

import json
import pathlib

import numpy as np
import pytest

deprl = pytest.importorskip(
    "deprl.dep_controller",
    reason="SKIPPED LOUDLY: DEP-RL (`deprl`, with torch) is not installed here; "
           "scripts/deprl-venv.sh makes a venv with it and runs this test",
)
gym = pytest.importorskip("gym", reason="SKIPPED LOUDLY: DEP-RL imports `gym`")

import somalab  # noqa: E402
from somalab.deprl import DEPRL_0_3_2_PARAMS as DEFAULT_PARAMS, DEP, OSTRICH_PARAMS  # noqa: E402

U = 2.0 ** -24  # float32 unit roundoff

SETS = {
    "default": DEFAULT_PARAMS,
    "ostrich": OSTRICH_PARAMS,
    "smoothed-global": dict(DEFAULT_PARAMS, normalization="global", kappa=5, s4avg=2, tau=40,
                            time_dist=10, buffer_size=200, bias_rate=0.002),
}
# Every distinct DEP entry of DEP-RL's experiments/ (data/deprl_experiments.json).
_FIXTURE = json.loads((pathlib.Path(__file__).parent / "data" / "deprl_experiments.json").read_text())
for _name, _entry in sorted(_FIXTURE["files"].items()):
    if _entry["DEP"] not in SETS.values():
        SETS["experiments/" + _name] = _entry["DEP"]


@pytest.fixture(scope="module")
def sensors():
    r = somalab.run("dep-pendulum", set={"run.duration": 12})
    x = np.stack([r.column(f"x{i}") for i in range(9)], 1)
    return x.astype(np.float32)  # what a float32 pipeline records


class Bound:
    """First-order bounds on |float32 − exact| for DEP-RL's quantities, tracked step by step."""

    def __init__(self, p, n_env, n):
        self.p, self.n_env, self.n = p, n_env, n
        self.s, self.e = [], []  # smoothed observations and their error bounds, per step
        self.dCn = np.zeros((n_env, n, n))
        self.dCb = np.zeros((n_env, n))
        self.dy_rest = np.zeros((n_env, n))  # the part of δy that does not come from δCb
        self.sech2_min = np.ones((n_env, n))
        self.y_prev = np.zeros((n_env, n))

    def step(self, t, obs, dep, y):
        p, a = self.p, float(self.p["s4avg"])
        s = dep.obs_smoothed.copy()
        if a > 1 and t > 0:
            e = (1 - 1 / a) * self.e[-1] + U * (2 * np.abs(obs - self.s[-1]) / a + np.abs(s))
        else:
            e = np.zeros_like(s)
        self.s.append(s)
        self.e.append(e)
        cap, td, tau = p["buffer_size"], p["time_dist"], p["tau"]
        if p["with_learning"] and min(t + 1, cap) > 2 + td:
            self._learn(t, dep)
        return self._act(dep, y)

    def _learn(self, t, dep):
        p, n = self.p, self.n
        td = p["time_dist"]
        L = min(t - td, p["tau"])
        S, E = self.s, self.e
        dC = np.zeros((self.n_env, n, n))
        absum = np.zeros((self.n_env, n, n))
        for k in range(2, L):
            i = t - k + 1  # buffer[-k] is step t − k + 1
            chi, v = S[i] - S[i - 1], S[i - td] - S[i - td - 1]
            dchi = U * np.abs(chi) + E[i] + E[i - 1]
            dv = U * np.abs(v) + E[i - td] + E[i - td - 1]
            dC += np.abs(chi)[:, :, None] * dv[:, None, :] + dchi[:, :, None] * np.abs(v)[:, None, :]
            absum += np.abs(chi)[:, :, None] * np.abs(v)[:, None, :]
        dC += (L + 1) * U * absum
        C, kappa, reg = dep.C, float(p["kappa"]), 10.0 ** (-p["regularization"])
        if p["normalization"] == "independent":
            norm = np.linalg.norm(C, axis=-1)  # row norms of R = −C
            dnorm = np.linalg.norm(dC, axis=-1) + n * U * norm
            f = kappa / (norm + reg)
            rel = dnorm / (norm + reg) + 2 * U
            self.dCn = f[:, None, :] * dC + np.abs(C) * (f * rel)[:, None, :] + U * np.abs(dep.C_norm)
        elif p["normalization"] == "global":
            norm = np.linalg.norm(C)
            dnorm = np.linalg.norm(dC) + C.size * U * norm
            f = kappa / (norm + reg)
            self.dCn = f * dC + np.abs(C) * f * (dnorm / (norm + reg) + 2 * U) + U * np.abs(dep.C_norm)
        else:
            self.dCn = dC
        if p["bias_rate"] >= 0:
            # Cb ← Cb − clip(ε_h y, ±0.05) − 0.001 Cb with y = tanh(… + Cb): an error in Cb feeds
            # back with the factor 0.999 − ε_h·sech² (negative feedback), kept signed; where the
            # clip is active with margin, y does not enter at all.
            eh = p["bias_rate"]
            lin = np.abs(eh * self.y_prev)
            clipped = lin - 0.05 > eh * (self.dy_rest + self.dCb)
            own = np.where(clipped, 0.999, 0.999 - eh * self.sech2_min)
            self.dCb = own * self.dCb + np.where(clipped, 0.0, eh * self.dy_rest) \
                + 4 * U * (np.abs(dep.Cb) + 0.05)

    def _act(self, dep, y):
        n, Cn, s, e = self.n, dep.C_norm, self.s[-1], self.e[-1]
        kappa, reg = float(self.p["kappa"]), 10.0 ** (-self.p["regularization"])
        q = np.einsum("ijk,ik->ij", Cn, s)
        aq = np.einsum("ijk,ik->ij", np.abs(Cn), np.abs(s))
        dq = np.einsum("ijk,ik->ij", self.dCn, np.abs(s)) + np.einsum("ijk,ik->ij", np.abs(Cn), e) + n * U * aq
        qn = np.linalg.norm(q, axis=-1, keepdims=True)
        g = 1.0 / (qn + reg)
        qh = q * g
        rel_g = (np.linalg.norm(dq, axis=-1, keepdims=True) + n * U * qn) * g + 2 * U
        dqh = g * dq + np.abs(qh) * rel_g + U * np.abs(qh)
        arg = kappa * qh + dep.Cb
        rest = kappa * dqh + U * np.abs(kappa * qh) + U * np.abs(arg)
        darg = rest + self.dCb
        # |tanh(a) − tanh(a′)| ≤ |a − a′| · max sech² over [a − δ, a + δ].
        near = np.minimum(np.maximum(np.abs(arg) - darg, 0.0), 350.0)
        far = np.minimum(np.abs(arg) + darg, 350.0)
        sech2_max, self.sech2_min = 1.0 / np.cosh(near) ** 2, 1.0 / np.cosh(far) ** 2
        rounding = 4 * U * np.abs(np.tanh(arg))
        self.dy_rest = np.minimum(rest * sech2_max + rounding, 2.0)
        self.y_prev = y
        return np.minimum(darg * sech2_max + rounding, 2.0)


@pytest.mark.parametrize("name", sorted(SETS))
@pytest.mark.parametrize("n_env", [1, 3])
def test_actions_match_deprl_within_float32_rounding(sensors, name, n_env):
    params = SETS[name]
    obs_space, act_space = gym.spaces.Box(-1, 1, (9,)), gym.spaces.Box(-1, 1, (9,))
    # deprl 0.3.2's defaults; the exact float64 actions, compared with the float32 bound.
    ref, ours = deprl.DEP(), DEP("deprl-0.3.2")
    ours.dtype = np.float64
    ref.initialize(obs_space, act_space)
    ours.initialize(obs_space, act_space)
    ref.set_params(dict(params))
    ours.set_params(dict(params))
    bound = Bound(params, n_env, 9)
    bounds, errors = [], []
    for t in range(800):
        o = sensors[t] if n_env == 1 else np.stack([sensors[t + 100 * e] for e in range(n_env)])
        a_ref = ref.step(o)
        a = ours.step(o.astype(np.float64))
        obs = np.atleast_2d(o.astype(np.float64))
        b = bound.step(t, obs, ours, a)
        err = np.abs(a - a_ref)
        assert np.all(err <= 2 * b), (t, err.max(), b[err > 2 * b])
        bounds.append(b.max())
        errors.append(err.max())
    bounds, errors = np.array(bounds), np.array(errors)
    # The bound must be informative: a wrong operation moves actions by O(0.1), so the bound
    # has to stay two orders below that on nearly every step, and far below on a typical one.
    p50, p95 = np.percentile(bounds, [50, 95])
    print(f"{name}, {n_env} env(s): max error {errors.max():.2e}, bound median {p50:.1e}, 95 % {p95:.1e}")
    assert p50 < 1e-3 and p95 < 1e-2, (p50, p95)
