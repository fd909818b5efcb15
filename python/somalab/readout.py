"""Linear readouts of a physical reservoir (docs/model/reservoir.md §1.3, §7.1): the
pseudoinverse and ridge fits used by the ``soft-*`` scenarios, recursive least squares with
forgetting, and FORCE learning (Sussillo & Abbott 2009), for any number of outputs, in numpy.

Every readout works on the augmented input ``r = [1, x]``: ``y = Wᵀ r``, ``W`` of shape
``(1 + n_inputs, n_outputs)``; ``weights`` is ``W[1:]`` and ``bias`` is ``W[0]``.
"""

import numpy as np

__all__ = ["Readout", "fit_pinv", "fit_ridge", "RLS", "FORCE"]


def _design(X):
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise ValueError(f"features: expected a 2-D array (T, n_inputs), found shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("features: every value must be finite")
    return np.hstack([np.ones((X.shape[0], 1)), X])


def _targets(Y, rows):
    Y = np.asarray(Y, dtype=np.float64)
    if Y.ndim == 1:
        Y = Y[:, None]
    if Y.ndim != 2 or Y.shape[0] != rows:
        raise ValueError(f"targets: expected {rows} rows, found shape {Y.shape}")
    if not np.all(np.isfinite(Y)):
        raise ValueError("targets: every value must be finite")
    return Y


class Readout:
    """A fitted linear readout ``y = bias + x @ weights``."""

    def __init__(self, W):
        self.W = np.asarray(W, dtype=np.float64)

    @property
    def weights(self):
        """``(n_inputs, n_outputs)``."""
        return self.W[1:]

    @property
    def bias(self):
        """``(n_outputs,)``."""
        return self.W[0]

    def predict(self, X):
        """Outputs for one feature row ``(n_inputs,)`` or many ``(T, n_inputs)``."""
        X = np.asarray(X, dtype=np.float64)
        return self.bias + X @ self.weights


def fit_pinv(X, Y, rcond=None, ridge=0.0):
    """``W = S⁺ Y`` by SVD of the augmented design matrix, with singular values below
    ``rcond·σ_max`` cut (numpy's default ``max(T, n+1)·ε`` when None) and an optional Tikhonov
    term ``σ/(σ² + ridge)`` (docs/model/reservoir.md §1.3)."""
    S = _design(X)
    Y = _targets(Y, S.shape[0])
    m, k = S.shape
    if rcond is None:
        rcond = max(m, k) * np.finfo(float).eps
    if not (np.isfinite(rcond) and rcond >= 0 and np.isfinite(ridge) and ridge >= 0):
        raise ValueError(f"rcond / ridge: {rcond} / {ridge}; expected finite values ≥ 0")
    U, sigma, Vt = np.linalg.svd(S, full_matrices=False)
    cut = rcond * sigma.max()
    inv = np.where((sigma > cut) & (sigma > 0), sigma / (sigma * sigma + ridge), 0.0)
    tol = max(m, k) * np.finfo(float).eps * sigma.max()
    if rcond == 0 and ridge == 0 and np.sum(sigma > tol) < k:
        raise ValueError(
            f"rcond = 0 and ridge = 0 on a {m}×{k} design matrix of numerical rank "
            f"{int(np.sum(sigma > tol))}: an exact inverse does not exist; give rcond > 0 or ridge > 0"
        )
    return Readout(Vt.T @ (inv[:, None] * (U.T @ Y)))


def fit_ridge(X, Y, ridge):
    """reservoirpy's ``Ridge``: ``(X̃ᵀX̃ + λI) W = X̃ᵀỸ`` on mean-centred data, bias
    ``ȳ − x̄ᵀW``."""
    X = np.asarray(X, dtype=np.float64)
    _design(X)
    Y = _targets(Y, X.shape[0])
    if not (np.isfinite(ridge) and ridge >= 0):
        raise ValueError(f"ridge: {ridge}; expected a finite value ≥ 0")
    xm, ym = X.mean(axis=0), Y.mean(axis=0)
    Xc, Yc = X - xm, Y - ym
    A = Xc.T @ Xc + ridge * np.eye(X.shape[1])
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        raise ValueError(f"ridge = {ridge}: the centred features are collinear; give a ridge > 0") from None
    d = np.diag(L)
    if (d.min() / d.max()) ** 2 < X.shape[1] * np.finfo(float).eps:
        raise ValueError(f"ridge = {ridge}: the centred features are collinear; give a ridge > 0")
    Wx = np.linalg.solve(A, Xc.T @ Yc)
    return Readout(np.vstack([ym - xm @ Wx, Wx]))


class RLS:
    """Recursive least squares with forgetting (docs/model/reservoir.md §7.1):
    ``k = P r/(λ + rᵀP r)``, ``e = Wᵀr − y``, ``W ← W − k eᵀ``, ``P ← (P − k rᵀP)/λ``,
    ``P₀ = I/alpha``. With ``forgetting = 1`` it is recursive ridge regression with ridge
    ``alpha`` on the augmented input."""

    def __init__(self, n_inputs, n_outputs, alpha=1.0, forgetting=1.0, W=None):
        if not (alpha > 0 and np.isfinite(alpha)):
            raise ValueError(f"alpha: {alpha}; expected a finite value > 0 (P₀ = I/alpha)")
        if not (0 < forgetting <= 1):
            raise ValueError(f"forgetting: {forgetting}; expected a factor in (0, 1]")
        self.P = np.eye(n_inputs + 1) / alpha
        self.W = np.zeros((n_inputs + 1, n_outputs)) if W is None else np.array(W, dtype=np.float64)
        self.forgetting = float(forgetting)

    @classmethod
    def warm(cls, readout, alpha=1.0, forgetting=1.0):
        """Starts from a fitted readout's weights."""
        n_in, n_out = readout.weights.shape
        return cls(n_in, n_out, alpha, forgetting, W=readout.W)

    def predict(self, x):
        """The output for one feature row."""
        return self.W[0] + np.asarray(x, dtype=np.float64) @ self.W[1:]

    def partial_fit(self, x, y):
        """One update with features ``x`` and target ``y``; returns the output before it."""
        r = np.concatenate([[1.0], np.asarray(x, dtype=np.float64)])
        y = np.atleast_1d(np.asarray(y, dtype=np.float64))
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
            raise ValueError("partial_fit: features and target must be finite")
        Pr = self.P @ r
        k = Pr / (self.forgetting + r @ Pr)
        out = self.W.T @ r
        self.W -= np.outer(k, out - y)
        self.P = (self.P - np.outer(k, Pr)) / self.forgetting
        return out

    def fit(self, X, Y):
        """``partial_fit`` over every row; returns the outputs before each update."""
        X = np.asarray(X, dtype=np.float64)
        Y = _targets(Y, X.shape[0])
        return np.array([self.partial_fit(x, y) for x, y in zip(X, Y)])


class FORCE(RLS):
    """FORCE learning (Sussillo & Abbott 2009): RLS on the reservoir's features while the
    readout's own output is fed back to the body; ``step(x, target)`` returns the output to feed
    back (the one before the update, whose error the update shrinks) and learns every
    ``every`` steps. ``alpha`` is the paper's 1/P(0) regulariser."""

    def __init__(self, n_inputs, n_outputs, alpha=1.0, forgetting=1.0, every=1, W=None):
        super().__init__(n_inputs, n_outputs, alpha, forgetting, W)
        if every < 1:
            raise ValueError(f"every: {every}; expected a step count ≥ 1")
        self.every = int(every)
        self.steps = 0

    def step(self, x, target=None):
        """One closed-loop step: the output for ``x``; with a ``target``, learn from it when due."""
        self.steps += 1
        if target is not None and self.steps % self.every == 0:
            return self.partial_fit(x, target)
        return self.predict(x)
