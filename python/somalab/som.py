"""Self-organizing maps with MiniSom's interface (MiniSom 2.3), trained by somalab's map
(docs/model/som.md §2.1, §6.1). Given the same data, seed and order, the final weights equal
MiniSom's to rounding."""

from collections import defaultdict
from math import sqrt
from warnings import warn

import numpy as np

from . import _native

__all__ = ["MiniSom"]

_LR_DECAYS = ("inverse_decay_to_zero", "linear_decay_to_zero", "asymptotic_decay")
_SIGMA_DECAYS = ("inverse_decay_to_one", "linear_decay_to_one", "asymptotic_decay")
_KERNELS = ("gaussian", "mexican_hat", "bubble", "triangle")


def _named(what, value, allowed):
    if callable(value):
        raise ValueError(
            f"{what}: somalab's map takes MiniSom's named functions ({', '.join(allowed)}), "
            "not a callable; use minisom itself for a custom one"
        )
    if value not in allowed:
        raise ValueError(f"{value} not supported. Functions available: {', '.join(allowed)}")
    return value


class MiniSom:
    """MiniSom's ``MiniSom`` on somalab's map.

    ``MiniSom(x, y, input_len, sigma=1, learning_rate=0.5, decay_function='asymptotic_decay',
    neighborhood_function='gaussian', topology='rectangular', activation_distance='euclidean',
    random_seed=None, sigma_decay_function='asymptotic_decay')``: the arguments, the random
    start weights (``RandomState(random_seed)``, uniform in [−1, 1), normalised) and the sample
    orders are MiniSom's. The activation distance is Euclidean; decay and distance callables
    are refused.
    """

    Y_HEX_CONV_FACTOR = (3.0 / 2.0) / sqrt(3)

    def __init__(self, x, y, input_len, sigma=1, learning_rate=0.5,
                 decay_function="asymptotic_decay", neighborhood_function="gaussian",
                 topology="rectangular", activation_distance="euclidean", random_seed=None,
                 sigma_decay_function="asymptotic_decay"):
        if sigma > sqrt(x * x + y * y):
            warn("Warning: sigma might be too high for the dimension of the map.")
        if topology not in ("hexagonal", "rectangular"):
            raise ValueError(f"{topology} not supported only hexagonal and rectangular available")
        _named("decay_function", decay_function, _LR_DECAYS)
        _named("sigma_decay_function", sigma_decay_function, _SIGMA_DECAYS)
        _named("neighborhood_function", neighborhood_function, _KERNELS)
        if activation_distance != "euclidean":
            raise ValueError(
                f"activation_distance {activation_distance!r}: somalab's map is Euclidean; "
                "use activation_distance='euclidean'"
            )
        if neighborhood_function in ("triangle", "bubble") and (divmod(sigma, 1)[1] != 0 or sigma < 1):
            warn("sigma should be an integer >=1 when triangle or bubble are used as neighborhood function")
        self._random_generator = np.random.RandomState(random_seed)
        self._learning_rate = learning_rate
        self._sigma = sigma
        self._input_len = input_len
        self.topology = topology
        self._shape = (x, y)
        weights = self._random_generator.rand(x, y, input_len) * 2 - 1
        weights /= np.linalg.norm(weights, axis=-1, keepdims=True)
        self._map = _native.Som(x, y, input_len, float(sigma), float(learning_rate),
                                neighborhood_function, topology, decay_function,
                                sigma_decay_function)
        self._set(weights)
        xx, yy = np.meshgrid(np.arange(x), np.arange(y))
        self._xx, self._yy = xx.astype(float), yy.astype(float)
        if topology == "hexagonal":
            self._xx[::-2] -= 0.5
            self._yy *= self.Y_HEX_CONV_FACTOR

    # weights ------------------------------------------------------------------------------

    def _set(self, weights):
        self._map.set_weights(np.ascontiguousarray(weights, dtype=np.float64).reshape(-1, self._input_len))

    def get_weights(self):
        """The weights, ``(x, y, input_len)`` (a copy: change them with ``_weights = …``)."""
        return self._map.weights().reshape(*self._shape, self._input_len)

    @property
    def _weights(self):
        return self.get_weights()

    @_weights.setter
    def _weights(self, w):
        self._set(np.asarray(w, dtype=np.float64))

    def _data(self, data):
        data = np.ascontiguousarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != self._input_len:
            raise ValueError(
                f"Received {data.shape[-1] if data.ndim else 0} features, expected {self._input_len}."
            )
        return data

    def random_weights_init(self, data):
        """Start weights drawn from the data rows, with MiniSom's generator."""
        data = self._data(data)
        w = self.get_weights()
        for i in range(self._shape[0]):
            for j in range(self._shape[1]):
                w[i, j] = data[self._random_generator.randint(len(data))]
        self._set(w)

    def pca_weights_init(self, data):
        """Start weights spanning the first two principal components (MiniSom's rule)."""
        if self._input_len == 1:
            raise ValueError("The data needs at least 2 features for pca initialization")
        data = self._data(data)
        if 1 in self._shape:
            warn("PCA initialization inappropriate:One of the dimensions of the map is 1.")
        vals, vecs = np.linalg.eigh(np.cov(data, rowvar=False))
        order = np.argsort(vals)[::-1]
        pc1, pc2 = vecs[:, order[0]], vecs[:, order[1]]
        mean = np.mean(data, axis=0)
        w = self.get_weights()
        for i, c1 in enumerate(np.linspace(-1, 1, self._shape[0])):
            for j, c2 in enumerate(np.linspace(-1, 1, self._shape[1])):
                w[i, j] = mean + c1 * pc1 + c2 * pc2
        self._set(w)

    # training -----------------------------------------------------------------------------

    def train(self, data, num_iteration, random_order=False, verbose=False, use_epochs=False,
              fixed_points=None):
        """MiniSom's ``train``: ``num_iteration`` updates (or epochs with ``use_epochs``), in
        data order or shuffled by the map's generator, with the decay time MiniSom uses."""
        if num_iteration < 1:
            raise ValueError("num_iteration must be > 1")
        if fixed_points:
            raise ValueError("fixed_points: not supported by somalab's map; use minisom for them")
        data = self._data(data)
        n = len(data)
        rng = self._random_generator if random_order else None
        if use_epochs:
            per_epoch = np.arange(n)
            if rng:
                rng.shuffle(per_epoch)
            order = np.tile(per_epoch, num_iteration)
            times = (np.arange(len(order)) // n).astype(np.float64)
        else:
            order = np.arange(num_iteration) % n
            if rng:
                rng.shuffle(order)
            times = np.arange(len(order), dtype=np.float64)
        self._map.train(data, order.astype(np.int64), times, float(num_iteration))
        if verbose:
            print("\n quantization error:", self.quantization_error(data))

    def train_random(self, data, num_iteration, verbose=False):
        """``train`` in random order."""
        self.train(data, num_iteration, random_order=True, verbose=verbose)

    def train_batch(self, data, num_iteration, verbose=False):
        """``train`` in data order."""
        self.train(data, num_iteration, random_order=False, verbose=verbose)

    # queries ------------------------------------------------------------------------------

    def winner(self, x):
        """``(i, j)`` of the node closest to ``x``."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        return tuple(int(v) for v in np.unravel_index(self._map.winner(x), self._shape))

    def activate(self, x):
        """Euclidean distance of ``x`` to every node, ``(x, y)``."""
        return np.linalg.norm(np.asarray(x, dtype=np.float64) - self.get_weights(), axis=-1)

    def quantization(self, data):
        """The winner's weights for every row."""
        data = self._data(data)
        return self._map.weights()[self._map.winners(data).astype(np.intp)]

    def quantization_error(self, data):
        """Mean distance of the rows to their winners."""
        return self._map.quantization_error(self._data(data))

    def topographic_error(self, data):
        """Share of rows whose two best nodes are not neighbours (NaN on a 1-by-1 map)."""
        if self._shape[0] * self._shape[1] == 1:
            warn("The topographic error is not defined for a 1-by-1 map.")
            return np.nan
        return self._map.topographic_error(self._data(data))

    def activation_response(self, data):
        """How often each node wins, ``(x, y)``."""
        return self._map.hits(self._data(data)).reshape(self._shape).astype(float)

    def win_map(self, data, return_indices=False):
        """``{(i, j): rows (or their indices) won by node (i, j)}``."""
        data = self._data(data)
        out = defaultdict(list)
        for i, w in enumerate(self._map.winners(data)):
            out[tuple(int(v) for v in np.unravel_index(w, self._shape))].append(i if return_indices else data[i])
        return out

    def labels_map(self, data, labels):
        """``{(i, j): Counter of the labels of the rows won by (i, j)}``."""
        from collections import Counter

        if len(data) != len(labels):
            raise ValueError("data and labels must have the same length.")
        out = defaultdict(list)
        for (i, w) in enumerate(self._map.winners(self._data(data))):
            out[tuple(int(v) for v in np.unravel_index(w, self._shape))].append(labels[i])
        return {k: Counter(v) for k, v in out.items()}

    def distance_map(self, scaling="sum"):
        """Each node's summed (or mean) weight distance to its lattice neighbours, scaled to a
        maximum of 1 (MiniSom's U-matrix)."""
        if scaling not in ("sum", "mean"):
            raise ValueError(f'scaling should be either "sum" or "mean" ("{scaling}" not valid)')
        w = self.get_weights()
        rows, cols = self._shape
        um = np.full((rows, cols, 8), np.nan)
        ii = [[0, -1, -1, -1, 0, 1, 1, 1]] * 2
        jj = [[-1, -1, 0, 1, 1, 1, 0, -1]] * 2
        if self.topology == "hexagonal":
            ii = [[1, 1, 1, 0, -1, 0], [0, 1, 0, -1, -1, -1]]
            jj = [[1, 0, -1, -1, 0, 1], [1, 0, -1, -1, 0, 1]]
        for a in range(rows):
            for b in range(cols):
                even = b % 2 == 0
                for k, (di, dj) in enumerate(zip(ii[even], jj[even])):
                    if 0 <= a + di < rows and 0 <= b + dj < cols:
                        um[a, b, k] = np.sqrt(np.dot(w[a, b] - w[a + di, b + dj], w[a, b] - w[a + di, b + dj]))
        um = np.nanmean(um, axis=2) if scaling == "mean" else np.nansum(um, axis=2)
        return um / um.max()

    def get_euclidean_coordinates(self):
        """Node positions on the plane, as MiniSom's ``(xx, yy)``."""
        return self._xx.T, self._yy.T

    def convert_map_to_euclidean(self, xy):
        """Plane coordinates of map coordinates ``xy``."""
        return self._xx.T[xy], self._yy.T[xy]
