"""somalab.som.MiniSom against PyPI's MiniSom 2.3.6, case by case: every kernel × topology ×
activation distance × decay of η × decay of σ × initialisation × order gives MiniSom's final
weights to 1e-12 (relative to their size), and MiniSom's winners, errors and maps; the bubble's
edge, fixed points, callables, pickling and in-place edits of ``_weights`` behave as MiniSom's."""

import copy
import itertools
import pickle
import warnings

import numpy as np
import pytest

from somalab.som import MiniSom

minisom = pytest.importorskip(
    "minisom", reason="SKIPPED LOUDLY: MiniSom is not installed (pip install minisom==2.3.6)")

KERNELS = ("gaussian", "bubble", "triangle", "mexican_hat")
TOPOLOGIES = ("rectangular", "hexagonal")
DISTANCES = ("euclidean", "cosine", "manhattan", "chebyshev")
LR_DECAYS = ("asymptotic_decay", "inverse_decay_to_zero", "linear_decay_to_zero")
SIGMA_DECAYS = ("asymptotic_decay", "inverse_decay_to_one", "linear_decay_to_one")
INITS = ("default", "random", "pca")
ORDERS = ("sequential", "random", "epochs")


def data(n=60, d=3, seed=0):
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.normal(c, 0.3, (n // 3, d)) for c in (-1.0, 0.0, 1.5)])


def pair(x, y, d, **args):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return minisom.MiniSom(x, y, d, **args), MiniSom(x, y, d, **args)


def close(ours, ref):
    """The largest difference relative to max(1, |w|): a few roundings of the weights' size
    (the Mexican hat drives weights far past the data)."""
    return np.max(np.abs(ours - ref) / np.maximum(1.0, np.abs(ref)))


def train_both(ref, ours, X, init, order, iterations=120):
    if init == "random":
        ref.random_weights_init(X)
        ours.random_weights_init(X)
    elif init == "pca":
        ref.pca_weights_init(X)
        ours.pca_weights_init(X)
    epochs = order == "epochs"
    n = 2 if epochs else iterations
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cosine of a zero vector, a hat's overflow
        ref.train(X, n, random_order=order == "random", use_epochs=epochs)
        ours.train(X, n, random_order=order == "random", use_epochs=epochs)


@pytest.mark.parametrize("kernel,topology", list(itertools.product(KERNELS, TOPOLOGIES)))
def test_every_case_ends_with_minisom_s_weights(kernel, topology):
    X = data()
    sigma = 2.0 if kernel in ("bubble", "triangle") else 1.3
    failures = []
    for distance, decay, sigma_decay, init, order in itertools.product(
            DISTANCES, LR_DECAYS, SIGMA_DECAYS, INITS, ORDERS):
        args = dict(sigma=sigma, learning_rate=0.4, decay_function=decay,
                    neighborhood_function=kernel, topology=topology, random_seed=7,
                    activation_distance=distance, sigma_decay_function=sigma_decay)
        ref, ours = pair(5, 4, 3, **args)
        assert np.array_equal(ours.get_weights(), ref.get_weights())
        train_both(ref, ours, X, init, order)
        gap = close(ours.get_weights(), ref.get_weights())
        if not gap < 1e-12:
            failures.append((distance, decay, sigma_decay, init, order, gap))
    assert not failures, f"{len(failures)} of 324 cases apart: {failures[:5]}"


@pytest.mark.parametrize("topology", TOPOLOGIES)
def test_measures_and_maps_are_minisom_s(topology):
    X = data()
    ref, ours = pair(6, 5, 3, sigma=1.3, learning_rate=0.4, topology=topology, random_seed=3)
    train_both(ref, ours, X, "random", "random", iterations=400)
    assert close(ours.get_weights(), ref.get_weights()) < 1e-12
    assert ours.quantization_error(X) == pytest.approx(ref.quantization_error(X), rel=1e-12)
    assert ours.topographic_error(X) == pytest.approx(ref.topographic_error(X), abs=1e-12)
    assert ours.distortion_measure(X) == pytest.approx(ref.distortion_measure(X), rel=1e-12)
    assert [ours.winner(x) for x in X] == [ref.winner(x) for x in X]
    assert np.array_equal(ours.activation_response(X), ref.activation_response(X))
    assert np.allclose(ours.distance_map(), ref.distance_map(), rtol=1e-12, atol=1e-12)
    assert np.allclose(ours.distance_map("mean"), ref.distance_map("mean"), rtol=1e-12, atol=1e-12)
    assert np.allclose(ours.quantization(X), ref.quantization(X), rtol=1e-12, atol=1e-12)
    assert {k: len(v) for k, v in ours.win_map(X).items()} == {k: len(v) for k, v in ref.win_map(X).items()}
    labels = [int(v > 0) for v in X[:, 0]]
    assert ours.labels_map(X, labels) == ref.labels_map(X, labels)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("distance", DISTANCES)
def test_batch_offline_training_is_minisom_s(kernel, distance):
    X = data()
    sigma = 2.0 if kernel in ("bubble", "triangle") else 1.3
    ref, ours = pair(5, 4, 3, sigma=sigma, learning_rate=0.4, neighborhood_function=kernel,
                     activation_distance=distance, random_seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref.train_batch_offline(X, 8)
        ours.train_batch_offline(X, 8)
    assert close(ours.get_weights(), ref.get_weights()) < 1e-12


def test_the_bubble_s_edge_is_compared_as_minisom_compares_it():
    # σ = 1 + 2⁻⁵² on a 3×12 map: 11 − σ rounds to 10, so a winner in column 11 leaves column
    # 10 out in MiniSom though |10 − 11| = 1 < σ. Compared as |Δ| < σ, the neighbours would
    # learn too, and the weights and winners part (0.23 apart on iris-like data).
    X = data(n=90, d=4, seed=11)
    sigma = 1.0 + np.finfo(float).eps
    ref, ours = pair(3, 12, 4, sigma=sigma, learning_rate=0.5, neighborhood_function="bubble",
                     sigma_decay_function="linear_decay_to_one", random_seed=2)
    train_both(ref, ours, X, "random", "random", iterations=900)
    assert close(ours.get_weights(), ref.get_weights()) < 1e-12
    assert [ours.winner(x) for x in X] == [ref.winner(x) for x in X]


def test_fixed_points_and_callables_train_as_minisom():
    X = data()
    fixed = {0: (0, 0), 5: (4, 3), 17: (2, 1)}
    ref, ours = pair(5, 4, 3, random_seed=9)
    ref.train(X, 200, random_order=True, fixed_points=fixed)
    ours.train(X, 200, random_order=True, fixed_points=fixed)
    assert close(ours.get_weights(), ref.get_weights()) < 1e-12

    def decay(lr, t, max_iter):
        return lr * np.exp(-3 * t / max_iter)

    def distance(x, w):
        return np.linalg.norm(np.subtract(x, w), axis=-1) ** 1.5

    ref, ours = pair(5, 4, 3, random_seed=9, decay_function=decay, activation_distance=distance)
    ref.train(X, 150, random_order=True)
    ours.train(X, 150, random_order=True)
    assert np.array_equal(ours.get_weights(), ref.get_weights())


def test_in_place_edits_of_the_weights_take_effect_and_training_keeps_the_array():
    som = MiniSom(5, 5, 1, random_seed=1)
    w = som._weights
    som._weights[2, 3] = 50.0
    assert som.winner([50.0]) == (2, 3)
    som.train(np.array([[49.0], [1.0]]), 10)
    assert som._weights is w  # trained in place: views taken before training see the result
    som._weights = np.zeros((5, 5, 1))
    som._weights[1, 1] = 2.0
    assert som.winner([2.1]) == (1, 1)


def test_a_pickled_or_copied_map_continues_training_bit_for_bit():
    X = data()
    som = MiniSom(6, 5, 3, sigma=1.5, random_seed=4)
    som.train(X, 100, random_order=True)
    thawed = pickle.loads(pickle.dumps(som))
    twin = copy.deepcopy(som)
    for s in (som, thawed, twin):
        s.train(X, 100, random_order=True)
    assert np.array_equal(thawed.get_weights(), som.get_weights())
    assert np.array_equal(twin.get_weights(), som.get_weights())


def test_bad_input_is_refused_with_minisom_s_errors_and_the_fix():
    with pytest.raises(ValueError, match="not supported"):
        MiniSom(3, 3, 2, neighborhood_function="gauss")
    with pytest.raises(ValueError, match="not supported"):
        MiniSom(3, 3, 2, activation_distance="hamming")
    som = MiniSom(3, 3, 2)
    with pytest.raises(ValueError, match="expected 2"):
        som.train(np.zeros((4, 3)), 10)
    with pytest.raises(Exception, match="finite"):
        som.train(np.array([[0.0, np.nan]]), 10)
    with pytest.raises(ValueError, match="out of boundaries"):
        som.train(np.zeros((4, 2)), 10, fixed_points={0: (3, 0)})
