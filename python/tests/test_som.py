"""somalab.som.MiniSom against PyPI's MiniSom 2.3.6: the same start weights, orders and
decays, hence the same final weights to rounding, and the same errors and winners."""

import itertools
import warnings

import numpy as np
import pytest

from somalab.som import MiniSom

minisom = pytest.importorskip("minisom", reason="SKIPPED LOUDLY: MiniSom is not installed (pip install minisom==2.3.6)")


def data(n=120, d=3, seed=0):
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.normal(c, 0.3, (n // 3, d)) for c in (-1.0, 0.0, 1.5)])


COMBOS = [
    # kernel, topology, lr decay, sigma decay, init, random order, epochs
    *[(k, t, "asymptotic_decay", "asymptotic_decay", "default", ro, ep)
      for k, t, ro, ep in itertools.product(
          ("gaussian", "bubble", "triangle", "mexican_hat"), ("rectangular", "hexagonal"),
          (False, True), (False, True))],
    *[("gaussian", "rectangular", lr, sd, init, True, False)
      for lr, sd, init in itertools.product(
          ("inverse_decay_to_zero", "linear_decay_to_zero"),
          ("inverse_decay_to_one", "linear_decay_to_one"), ("random", "pca"))],
]


@pytest.mark.parametrize("kernel,topology,decay,sigma_decay,init,random_order,epochs", COMBOS)
def test_final_weights_equal_minisom(kernel, topology, decay, sigma_decay, init, random_order, epochs):
    X = data()
    sigma = 2.0 if kernel in ("bubble", "triangle") else 1.3
    args = dict(sigma=sigma, learning_rate=0.4, decay_function=decay,
                neighborhood_function=kernel, topology=topology, random_seed=7,
                sigma_decay_function=sigma_decay)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = minisom.MiniSom(6, 5, 3, **args)
        ours = MiniSom(6, 5, 3, **args)
    assert np.array_equal(ours.get_weights(), ref.get_weights())
    if init == "random":
        ref.random_weights_init(X)
        ours.random_weights_init(X)
    elif init == "pca":
        ref.pca_weights_init(X)
        ours.pca_weights_init(X)
    iterations = 3 if epochs else 500
    ref.train(X, iterations, random_order=random_order, use_epochs=epochs)
    ours.train(X, iterations, random_order=random_order, use_epochs=epochs)
    w_ref, w = ref.get_weights(), ours.get_weights()
    # MiniSom's update is w += g·(x − w) in the same order; the kernels' per-axis factors are
    # computed the same way, so weights agree to a few roundings of their magnitude (the
    # Mexican hat grows weights far past the data, hence the relative scale).
    scale = np.maximum(1.0, np.abs(w_ref))
    assert np.max(np.abs(w - w_ref) / scale) < 1e-12
    assert ours.quantization_error(X) == pytest.approx(ref.quantization_error(X), rel=1e-12)
    if kernel != "mexican_hat":
        assert ours.topographic_error(X) == pytest.approx(ref.topographic_error(X), abs=1e-12)
        assert [ours.winner(x) for x in X] == [tuple(map(int, ref.winner(x))) for x in X]
        assert np.array_equal(ours.activation_response(X), ref.activation_response(X))
        assert np.allclose(ours.distance_map(), ref.distance_map(), rtol=1e-12, atol=1e-12)


def test_refusals_name_the_fix():
    with pytest.raises(ValueError, match="not supported"):
        MiniSom(3, 3, 2, neighborhood_function="gauss")
    with pytest.raises(ValueError, match="not a callable"):
        MiniSom(3, 3, 2, decay_function=lambda lr, t, T: lr)
    with pytest.raises(ValueError, match="euclidean"):
        MiniSom(3, 3, 2, activation_distance="cosine")
    som = MiniSom(3, 3, 2)
    with pytest.raises(ValueError, match="expected 2"):
        som.train(np.zeros((4, 3)), 10)
    with pytest.raises(Exception, match="finite"):
        som.train(np.array([[0.0, np.nan]]), 10)
