"""The readouts: exact on noise-free linear data; RLS is recursive ridge regression; FORCE
learns a target it feeds back."""

import numpy as np
import pytest

from somalab import readout


def linear_data(t=200, n=6, m=3, seed=1):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(t, n))
    W = rng.normal(size=(n, m))
    b = rng.normal(size=m)
    return X, X @ W + b, W, b


def test_pinv_and_ridge_recover_a_noise_free_linear_map():
    X, Y, W, b = linear_data()
    for fit in (readout.fit_pinv(X, Y), readout.fit_ridge(X, Y, ridge=0.0)):
        # Well-conditioned 200×7 least squares: the solution is exact to a few ε·cond.
        assert np.allclose(fit.weights, W, atol=1e-10)
        assert np.allclose(fit.bias, b, atol=1e-10)
        assert np.allclose(fit.predict(X), Y, atol=1e-10)


def test_ridge_shrinks_and_pinv_cut_refuses_singular_designs():
    X, Y, W, _ = linear_data()
    assert np.linalg.norm(readout.fit_ridge(X, Y, ridge=50.0).weights) < np.linalg.norm(W)
    Xs = np.hstack([X, X[:, :1]])  # a repeated column: rank deficient
    with pytest.raises(ValueError, match="rank"):
        readout.fit_pinv(Xs, Y, rcond=0.0)
    assert np.allclose(readout.fit_pinv(Xs, Y).predict(Xs), Y, atol=1e-9)
    with pytest.raises(ValueError, match="collinear"):
        readout.fit_ridge(Xs, Y, ridge=0.0)
    with pytest.raises(ValueError, match="finite"):
        readout.fit_pinv(np.array([[np.nan]]), np.array([1.0]))


def test_rls_equals_ridge_regression_on_the_augmented_input():
    X, Y, _, _ = linear_data(t=80)
    Y = Y + np.random.default_rng(2).normal(0, 0.1, Y.shape)
    alpha = 0.5
    rls = readout.RLS(X.shape[1], Y.shape[1], alpha=alpha)
    rls.fit(X, Y)
    S = np.hstack([np.ones((len(X), 1)), X])
    W = np.linalg.solve(S.T @ S + alpha * np.eye(S.shape[1]), S.T @ Y)
    # RLS with P₀ = I/α and no forgetting is the exact recursive form of this ridge solution;
    # 80 rank-one updates lose a few digits against the direct solve.
    assert np.allclose(rls.W, W, rtol=1e-8, atol=1e-10)


def test_forgetting_tracks_a_changed_map():
    X, Y, _, _ = linear_data(t=400, m=1)
    X2, Y2, W2, b2 = linear_data(t=400, m=1, seed=9)
    rls = readout.RLS(X.shape[1], 1, alpha=1.0, forgetting=0.97)
    rls.fit(X, Y)
    rls.fit(X2, Y2)
    # The first map's rows weigh λ^400 ≈ 5e-6 against the second's, so the weights sit within
    # a few 1e-5 of the new map (whose coefficients are of order 1).
    assert np.allclose(rls.W[1:], W2, atol=1e-4) and np.allclose(rls.W[0], b2, atol=1e-4)


def test_force_learns_a_sine_from_a_random_reservoir():
    # A fixed random tanh network driven by its own (learned) output: the FORCE setting.
    rng = np.random.default_rng(0)
    n, g, dt = 200, 1.2, 0.01
    J = g * rng.normal(0, 1 / np.sqrt(n), (n, n))
    wf = rng.uniform(-1, 1, n)
    x = 0.5 * rng.normal(size=n)
    force = readout.FORCE(n, 1, alpha=1.0, every=2)
    target = lambda t: np.sin(2 * np.pi * t)
    z = np.zeros(1)
    for k in range(3000):
        r = np.tanh(x)
        z = force.step(r, target(k * dt))
        x = x + dt / 0.1 * (-x + J @ r + wf * z[0])
    err = []
    for k in range(3000, 3300):  # learning off: the loop must keep the sine by itself
        r = np.tanh(x)
        z = force.predict(r)
        x = x + dt / 0.1 * (-x + J @ r + wf * z[0])
        err.append(z[0] - target(k * dt))
    assert np.sqrt(np.mean(np.square(err))) < 0.1
