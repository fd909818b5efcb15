"""Self-organizing maps with MiniSom 2.3.6's interface and semantics (docs/model/som.md §2.1,
§6.1; docs/python.md, "Coming from MiniSom").

``from somalab.som import MiniSom`` in place of ``from minisom import MiniSom``: the constructor,
attributes (``_weights`` is a plain, writable array, as in MiniSom), methods and private helpers
are MiniSom's. Training with MiniSom's named kernels, decays and distances runs in Rust
(``somalab._native.minisom_train``); where a callable is given, or a method is replaced, the
same training runs in Python, as MiniSom does. Given the same seed, data and order, the final
weights equal MiniSom's to rounding.
"""

from collections import Counter, defaultdict
from math import sqrt
from sys import stdout
from time import time
from datetime import timedelta
from warnings import warn

import numpy as np

from . import _native

__all__ = ["MiniSom"]


def _iteration_indexes(data_len, num_iterations, random_generator=None, use_epochs=False):
    """The row drawn at each update: MiniSom's order (shuffled by ``random_generator``)."""
    if use_epochs:
        per_epoch = np.arange(data_len)
        if random_generator:
            random_generator.shuffle(per_epoch)
        return np.tile(per_epoch, num_iterations)
    order = np.arange(num_iterations) % data_len
    if random_generator:
        random_generator.shuffle(order)
    return order


def _verbose(iterations):
    """Yields ``iterations`` while printing MiniSom's progress line."""
    m = len(iterations)
    digits = len(str(m))
    stdout.write(f"\r [ {0:{digits}} / {m} ]   0% - ? it/s")
    start = time()
    for i, it in enumerate(iterations):
        yield it
        left = str(timedelta(seconds=((m - i + 1) * (time() - start)) / (i + 1)))[:7]
        stdout.write(f"\r [ {i + 1:{digits}} / {m} ] {100 * (i + 1) / m:3.0f}% - {left} left ")


def _unit_norm(x):
    return np.sqrt(np.dot(x, x.T))


class MiniSom:
    """MiniSom 2.3.6's ``MiniSom``, with training in Rust on its named paths.

    ``MiniSom(x, y, input_len, sigma=1, learning_rate=0.5, decay_function='asymptotic_decay',
    neighborhood_function='gaussian', topology='rectangular', activation_distance='euclidean',
    random_seed=None, sigma_decay_function='asymptotic_decay')``. ``decay_function`` and
    ``activation_distance`` may be callables, ``decay_function(learning_rate, t, max_iter)`` and
    ``activation_distance(x, w)`` (``w`` of shape ``(x, y, input_len)``); then training calls
    them from Python at every update, at MiniSom's speed.
    """

    Y_HEX_CONV_FACTOR = (3.0 / 2.0) / sqrt(3)

    def __init__(self, x, y, input_len, sigma=1, learning_rate=0.5,
                 decay_function="asymptotic_decay", neighborhood_function="gaussian",
                 topology="rectangular", activation_distance="euclidean", random_seed=None,
                 sigma_decay_function="asymptotic_decay"):
        if sigma > sqrt(x * x + y * y):
            warn("Warning: sigma might be too high for the dimension of the map.")
        self._random_generator = np.random.RandomState(random_seed)
        self._learning_rate = learning_rate
        self._sigma = sigma
        self._input_len = input_len
        # Uniform in [-1, 1), each node scaled to unit length: MiniSom's draw, value for value.
        self._weights = self._random_generator.rand(x, y, input_len) * 2 - 1
        self._weights /= np.linalg.norm(self._weights, axis=-1, keepdims=True)
        self._activation_map = np.zeros((x, y))
        self._neigx = np.arange(x)
        self._neigy = np.arange(y)
        if topology not in ("hexagonal", "rectangular"):
            raise ValueError(f"{topology} not supported only hexagonal and rectangular available")
        self.topology = topology
        self._xx, self._yy = np.meshgrid(self._neigx, self._neigy)
        self._xx = self._xx.astype(float)
        self._yy = self._yy.astype(float)
        if topology == "hexagonal":
            self._xx[::-2] -= 0.5
            self._yy *= self.Y_HEX_CONV_FACTOR
            if neighborhood_function == "triangle":
                warn("triangle neighborhood function does not take in account hexagonal topology")

        lr_decays = {"inverse_decay_to_zero": self._inverse_decay_to_zero,
                     "linear_decay_to_zero": self._linear_decay_to_zero,
                     "asymptotic_decay": self._asymptotic_decay}
        if isinstance(decay_function, str):
            if decay_function not in lr_decays:
                raise ValueError(f"{decay_function} not supported. Functions available: "
                                 f"{', '.join(lr_decays)}")
            self._learning_rate_decay_function = lr_decays[decay_function]
        elif callable(decay_function):
            self._learning_rate_decay_function = decay_function

        sigma_decays = {"inverse_decay_to_one": self._inverse_decay_to_one,
                        "linear_decay_to_one": self._linear_decay_to_one,
                        "asymptotic_decay": self._asymptotic_decay}
        if sigma_decay_function not in sigma_decays:
            raise ValueError(f"{sigma_decay_function} not supported. Functions available: "
                             f"{', '.join(sigma_decays)}")
        self._sigma_decay_function = sigma_decays[sigma_decay_function]

        kernels = {"gaussian": self._gaussian, "mexican_hat": self._mexican_hat,
                   "bubble": self._bubble, "triangle": self._triangle}
        if neighborhood_function not in kernels:
            raise ValueError(f"{neighborhood_function} not supported. Functions available: "
                             f"{', '.join(kernels)}")
        if neighborhood_function in ("triangle", "bubble") and (divmod(sigma, 1)[1] != 0 or sigma < 1):
            warn("sigma should be an integer >=1 when triangle or bubble are used as neighborhood function")
        self.neighborhood = kernels[neighborhood_function]

        distances = {"euclidean": self._euclidean_distance, "cosine": self._cosine_distance,
                     "manhattan": self._manhattan_distance, "chebyshev": self._chebyshev_distance}
        if isinstance(activation_distance, str):
            if activation_distance not in distances:
                raise ValueError(f"{activation_distance} not supported. Distances available: "
                                 f"{', '.join(distances)}")
            self._activation_distance = distances[activation_distance]
        elif callable(activation_distance):
            self._activation_distance = activation_distance

    # the map's geometry --------------------------------------------------------------------

    def get_weights(self):
        """The codebook, ``(x, y, input_len)``: the map's own array, not a copy."""
        return self._weights

    def get_euclidean_coordinates(self):
        """Node positions on the plane, ``(xx, yy)``, node ``(i, j)`` at ``(xx[i, j], yy[i, j])``."""
        return self._xx.T, self._yy.T

    def convert_map_to_euclidean(self, xy):
        """Plane coordinates of map coordinates ``xy``."""
        return self._xx.T[xy], self._yy.T[xy]

    # decays ------------------------------------------------------------------------------

    def _inverse_decay_to_zero(self, learning_rate, t, max_iter):
        """``η C / (C + t)`` with ``C = max_iter / 100``."""
        C = max_iter / 100.0
        return learning_rate * C / (C + t)

    def _linear_decay_to_zero(self, learning_rate, t, max_iter):
        """``η (1 − t / max_iter)``."""
        return learning_rate * (1 - t / max_iter)

    def _inverse_decay_to_one(self, sigma, t, max_iter):
        """``σ / (1 + t (σ − 1) / max_iter)``."""
        C = (sigma - 1) / max_iter
        return sigma / (1 + (t * C))

    def _linear_decay_to_one(self, sigma, t, max_iter):
        """``σ + t (1 − σ) / max_iter``."""
        return sigma + (t * (1 - sigma) / max_iter)

    def _asymptotic_decay(self, dynamic_parameter, t, max_iter):
        """``v / (1 + t / (max_iter / 2))``, a third of ``v`` at the end."""
        return dynamic_parameter / (1 + t / (max_iter / 2))

    # kernels (a winner c, a width sigma; an (x, y) array) ---------------------------------

    def _gaussian(self, c, sigma):
        """``exp(−Δx²/2σ²) exp(−Δy²/2σ²)`` over the plane coordinates."""
        d = 2 * sigma * sigma
        ax = np.exp(-np.power(self._xx - self._xx.T[c], 2) / d)
        ay = np.exp(-np.power(self._yy - self._yy.T[c], 2) / d)
        return (ax * ay).T

    def _mexican_hat(self, c, sigma):
        """``exp(−p/2σ²)(1 − p/σ²)`` with ``p`` the squared plane distance."""
        p = np.power(self._xx - self._xx.T[c], 2) + np.power(self._yy - self._yy.T[c], 2)
        d = 2 * sigma * sigma
        return (np.exp(-p / d) * (1 - 2 / d * p)).T

    def _bubble(self, c, sigma):
        """1 where ``c − σ < index < c + σ`` on both grid axes, else 0."""
        ax = np.logical_and(self._neigx > c[0] - sigma, self._neigx < c[0] + sigma)
        ay = np.logical_and(self._neigy > c[1] - sigma, self._neigy < c[1] + sigma)
        return np.outer(ax, ay) * 1.0

    def _triangle(self, c, sigma):
        """``max(0, σ − |Δi|) max(0, σ − |Δj|)`` over grid indices."""
        tx = (-abs(c[0] - self._neigx)) + sigma
        ty = (-abs(c[1] - self._neigy)) + sigma
        tx[tx < 0] = 0.0
        ty[ty < 0] = 0.0
        return np.outer(tx, ty)

    # activation distances (a sample x, the codebook w; an (x, y) array) -------------------

    def _cosine_distance(self, x, w):
        num = (w * x).sum(axis=2)
        denum = np.multiply(np.linalg.norm(w, axis=2), np.linalg.norm(x))
        return 1 - num / (denum + 1e-8)

    def _euclidean_distance(self, x, w):
        return np.linalg.norm(np.subtract(x, w), axis=-1)

    def _manhattan_distance(self, x, w):
        return np.linalg.norm(np.subtract(x, w), ord=1, axis=-1)

    def _chebyshev_distance(self, x, w):
        # MiniSom's form: the largest signed difference.
        return np.max(np.subtract(x, w), axis=-1)

    # checks ------------------------------------------------------------------------------

    def _check_iteration_number(self, num_iteration):
        if num_iteration < 1:
            raise ValueError("num_iteration must be > 1")

    def _check_input_len(self, data):
        """A ``ValueError`` unless the rows of ``data`` have ``input_len`` values."""
        found = len(data[0])
        if self._input_len != found:
            raise ValueError(f"Received {found} features, expected {self._input_len}.")

    def _check_fixed_points(self, fixed_points, data):
        rows, cols = self._weights.shape[0], self._weights.shape[1]
        for k, (i, j) in fixed_points.items():
            if not isinstance(k, int):
                raise TypeError("fixed points indexes must be integers.")
            if k >= len(data) or k < 0:
                raise ValueError("an index of a fixed point cannot be grater than len(data) or less than 0.")
            if i >= rows or j >= cols:
                raise ValueError("coordinates for fixed point are out of boundaries.")
            if i < 0 or j < 0:
                raise ValueError("coordinates cannot be negative.")

    # one sample --------------------------------------------------------------------------

    def _activate(self, x):
        self._activation_map = self._activation_distance(x, self._weights)

    def activate(self, x):
        """The activation (distance) of every node for ``x``, ``(x, y)``."""
        self._activate(x)
        return self._activation_map

    def winner(self, x):
        """``(i, j)`` of the node of least activation for ``x`` (the first, on ties)."""
        self._activate(x)
        return np.unravel_index(self._activation_map.argmin(), self._activation_map.shape)

    def update(self, x, win, t, max_iteration):
        """One step towards ``x`` around ``win`` at decay time ``t`` of ``max_iteration``:
        ``w += η(t) h(win, σ(t)) (x − w)``."""
        eta = self._learning_rate_decay_function(self._learning_rate, t, max_iteration)
        sig = self._sigma_decay_function(self._sigma, t, max_iteration)
        g = self.neighborhood(win, sig) * eta
        self._weights += np.einsum("ij, ijk->ijk", g, x - self._weights)

    # initialisation ----------------------------------------------------------------------

    def random_weights_init(self, data):
        """Every node a row of ``data`` drawn with the map's generator."""
        self._check_input_len(data)
        it = np.nditer(self._activation_map, flags=["multi_index"])
        while not it.finished:
            self._weights[it.multi_index] = data[self._random_generator.randint(len(data))]
            it.iternext()

    def pca_weights_init(self, data):
        """Nodes spread over the plane of the first two principal components around the mean
        (``mean + c1 pc1 + c2 pc2``, ``c1, c2`` in ``linspace(−1, 1)``)."""
        if self._input_len == 1:
            raise ValueError("The data needs at least 2 features for pca initialization")
        self._check_input_len(data)
        if len(self._neigx) == 1 or len(self._neigy) == 1:
            warn("PCA initialization inappropriate:One of the dimensions of the map is 1.")
        vals, vecs = np.linalg.eigh(np.cov(data, rowvar=False))
        order = np.argsort(vals)[::-1]
        pc1, pc2 = vecs[:, order[0]], vecs[:, order[1]]
        mean = np.mean(data, axis=0)
        for i, c1 in enumerate(np.linspace(-1, 1, len(self._neigx))):
            for j, c2 in enumerate(np.linspace(-1, 1, len(self._neigy))):
                self._weights[i, j] = mean + c1 * pc1 + c2 * pc2

    # training ----------------------------------------------------------------------------

    def _named_paths(self):
        """The names of the kernel, decays and distance when all are MiniSom's own (so Rust
        may train), else None."""
        def name(f, table):
            if getattr(f, "__self__", None) is not self:
                return None
            for n, method in table.items():
                if getattr(f, "__func__", None) is method:
                    return n
            return None

        cls = MiniSom
        names = (
            name(self.neighborhood, {"gaussian": cls._gaussian, "mexican_hat": cls._mexican_hat,
                                     "bubble": cls._bubble, "triangle": cls._triangle}),
            name(self._learning_rate_decay_function,
                 {"inverse_decay_to_zero": cls._inverse_decay_to_zero,
                  "linear_decay_to_zero": cls._linear_decay_to_zero,
                  "asymptotic_decay": cls._asymptotic_decay}),
            name(self._sigma_decay_function,
                 {"inverse_decay_to_one": cls._inverse_decay_to_one,
                  "linear_decay_to_one": cls._linear_decay_to_one,
                  "asymptotic_decay": cls._asymptotic_decay}),
            name(self._activation_distance,
                 {"euclidean": cls._euclidean_distance, "cosine": cls._cosine_distance,
                  "manhattan": cls._manhattan_distance, "chebyshev": cls._chebyshev_distance}),
        )
        # update and winner replaced on the instance or in a subclass: MiniSom's loop calls them.
        plain = type(self).update is cls.update and type(self).winner is cls.winner \
            and "update" not in vars(self) and "winner" not in vars(self)
        return names if plain and None not in names else None

    def _native_weights(self):
        """The codebook as a C-ordered float64 ``(x, y, input_len)`` array: the map's own when
        it is one, else a converted copy that becomes the map's."""
        shape = (len(self._neigx), len(self._neigy), self._input_len)
        w = self._weights
        if not (isinstance(w, np.ndarray) and w.dtype == np.float64 and w.shape == shape
                and w.flags.c_contiguous and w.flags.writeable):
            w = np.ascontiguousarray(w, dtype=np.float64).reshape(shape).copy()
            self._weights = w
        return w

    def train(self, data, num_iteration, random_order=False, verbose=False, use_epochs=False,
              fixed_points=None):
        """``num_iteration`` updates (with ``use_epochs``, that many passes over the data, the
        decay time constant within a pass), in data order or shuffled by the map's generator;
        ``fixed_points = {row: (i, j)}`` makes node ``(i, j)`` the winner of that row."""
        self._check_iteration_number(num_iteration)
        self._check_input_len(data)
        rng = self._random_generator if random_order else None
        iterations = _iteration_indexes(len(data), num_iteration, rng, use_epochs)
        if fixed_points:
            self._check_fixed_points(fixed_points, data)
        else:
            fixed_points = {}
        n = len(data)
        names = self._named_paths()
        if names is not None:
            kernel, decay, sigma_decay, distance = names
            rows = np.ascontiguousarray(data, dtype=np.float64)
            fixed = np.full(n, -1, dtype=np.int64)
            cols = self._weights.shape[1]
            for k, (i, j) in fixed_points.items():
                fixed[k] = i * cols + j
            if use_epochs:
                times = (np.arange(len(iterations)) // n).astype(np.float64)
            else:
                times = np.arange(len(iterations), dtype=np.float64)
            _native.minisom_train(self._native_weights(), rows, iterations.astype(np.int64), times,
                                  float(num_iteration), fixed, float(self._sigma),
                                  float(self._learning_rate), kernel, self.topology, decay,
                                  sigma_decay, distance)
        else:
            steps = _verbose(iterations) if verbose else iterations
            for t, row in enumerate(steps):
                decay_time = int(t / n) if use_epochs else int(t)
                win = fixed_points.get(row, self.winner(data[row]))
                self.update(data[row], win, decay_time, num_iteration)
        if verbose:
            print("\n quantization error:", self.quantization_error(data))

    def train_random(self, data, num_iteration, verbose=False):
        """``train`` in random order."""
        self.train(data, num_iteration, random_order=True, verbose=verbose)

    def train_batch(self, data, num_iteration, verbose=False):
        """``train`` in data order."""
        self.train(data, num_iteration, random_order=False, verbose=verbose)

    def train_batch_offline(self, data, num_iteration, verbose=False):
        """Kohonen's batch map (Essentials of the SOM, 2013), MiniSom's form: each of
        ``num_iteration`` passes moves every node that any row reaches to
        ``(1 − η) w + η Σ h x / Σ h`` (η and σ decayed per pass)."""
        self._check_iteration_number(num_iteration)
        self._check_input_len(data)
        names = self._named_paths()
        if names is not None:
            kernel, decay, sigma_decay, distance = names
            _native.minisom_train_batch_offline(
                self._native_weights(), np.ascontiguousarray(data, dtype=np.float64),
                int(num_iteration), float(self._sigma), float(self._learning_rate), kernel,
                self.topology, decay, sigma_decay, distance)
        else:
            passes = range(num_iteration)
            for it in (_verbose(passes) if verbose else passes):
                eta = self._learning_rate_decay_function(self._learning_rate, it, num_iteration)
                sigma = self._sigma_decay_function(self._sigma, it, num_iteration)
                num = np.zeros_like(self._weights)
                den = np.zeros((self._weights.shape[0], self._weights.shape[1]))
                for sample in data:
                    g = self.neighborhood(self.winner(sample), sigma)
                    num += g[:, :, np.newaxis] * sample
                    den += g
                new = num / np.where(den[:, :, np.newaxis] > 0, den[:, :, np.newaxis], 1.0)
                reached = den > 0
                self._weights[reached] = (1 - eta) * self._weights[reached] + eta * new[reached]
        if verbose:
            print(f"Quantization Error: {self.quantization_error(data):.4f}")

    # measures ----------------------------------------------------------------------------

    def _distance_from_weights(self, data):
        """``d[k, n]``, the Euclidean distance of row ``k`` to node ``n`` (flat), by MiniSom's
        expansion ``√max(0, x² − 2x·w + w²)``."""
        x = np.array(data)
        w = self._weights.reshape(-1, self._weights.shape[2])
        x_sq = np.power(x, 2).sum(axis=1, keepdims=True)
        w_sq = np.power(w, 2).sum(axis=1, keepdims=True)
        cross = np.dot(x, w.T)
        return np.sqrt(np.maximum(0, -2 * cross + x_sq + w_sq.T))

    def quantization(self, data):
        """The winner's weights for every row."""
        self._check_input_len(data)
        winners = np.argmin(self._distance_from_weights(data), axis=1)
        return self._weights[np.unravel_index(winners, self._weights.shape[:2])]

    def quantization_error(self, data):
        """Mean distance of the rows to their winners' weights."""
        self._check_input_len(data)
        return np.linalg.norm(data - self.quantization(data), axis=1).mean()

    def distortion_measure(self, data):
        """``Σ_rows Σ_nodes h(winner, σ) ‖x − w‖`` at the start width σ."""
        total = 0
        for x in data:
            total += np.multiply(self.neighborhood(self.winner(x), self._sigma),
                                 np.linalg.norm(x - self.get_weights(), axis=2)).sum()
        return total

    def topographic_error(self, data):
        """Share of rows whose two best nodes are not neighbours (NaN on a 1-by-1 map)."""
        self._check_input_len(data)
        if np.prod(self._activation_map.shape) == 1:
            warn("The topographic error is not defined for a 1-by-1 map.")
            return np.nan
        if self.topology == "hexagonal":
            return self._topographic_error_hexagonal(data)
        return self._topographic_error_rectangular(data)

    def _topographic_error_hexagonal(self, data):
        best_two = np.argsort(self._distance_from_weights(data), axis=1)[:, :2]
        pairs = np.array([[self._get_euclidean_coordinates_from_index(a),
                           self._get_euclidean_coordinates_from_index(b)] for a, b in best_two])
        adjacent = [np.isclose(1, np.linalg.norm(p - q)) for p, q in pairs]
        return 1 - np.mean(adjacent)

    def _topographic_error_rectangular(self, data):
        best_two = np.argsort(self._distance_from_weights(data), axis=1)[:, :2]
        bx, by = np.unravel_index(best_two, self._weights.shape[:2])
        step = np.linalg.norm(np.hstack([np.diff(bx), np.diff(by)]), axis=1)
        return (step > 1.42).mean()

    def _get_euclidean_coordinates_from_index(self, index):
        if index < 0:
            return (-1, -1)
        cols = self._weights.shape[1]
        return self.convert_map_to_euclidean((int(index / cols), index % cols))

    def activation_response(self, data):
        """How often each node wins, ``(x, y)``."""
        self._check_input_len(data)
        hits = np.zeros((self._weights.shape[0], self._weights.shape[1]))
        for x in data:
            hits[self.winner(x)] += 1
        return hits

    def win_map(self, data, return_indices=False):
        """``{(i, j): the rows (or their indices) won by node (i, j)}``."""
        self._check_input_len(data)
        won = defaultdict(list)
        for k, x in enumerate(data):
            won[self.winner(x)].append(k if return_indices else x)
        return won

    def labels_map(self, data, labels):
        """``{(i, j): Counter of the labels of the rows won by (i, j)}``."""
        self._check_input_len(data)
        if not len(data) == len(labels):
            raise ValueError("data and labels must have the same length.")
        won = defaultdict(list)
        for x, label in zip(data, labels):
            won[self.winner(x)].append(label)
        for node in won:
            won[node] = Counter(won[node])
        return won

    def distance_map(self, scaling="sum"):
        """The U-matrix: each node's summed (or mean) Euclidean weight distance to its lattice
        neighbours (8 on a rectangular map, 6 on a hexagonal one), scaled to a maximum of 1."""
        if scaling not in ("sum", "mean"):
            raise ValueError(f'scaling should be either "sum" or "mean" ("{scaling}" not valid)')
        rows, cols = self._weights.shape[0], self._weights.shape[1]
        um = np.nan * np.zeros((rows, cols, 8))
        ii = [[0, -1, -1, -1, 0, 1, 1, 1]] * 2
        jj = [[-1, -1, 0, 1, 1, 1, 0, -1]] * 2
        if self.topology == "hexagonal":
            ii = [[1, 1, 1, 0, -1, 0], [0, 1, 0, -1, -1, -1]]
            jj = [[1, 0, -1, -1, 0, 1], [1, 0, -1, -1, 0, 1]]
        for a in range(rows):
            for b in range(cols):
                here = self._weights[a, b]
                even = b % 2 == 0
                for k, (di, dj) in enumerate(zip(ii[even], jj[even])):
                    if 0 <= a + di < rows and 0 <= b + dj < cols:
                        um[a, b, k] = _unit_norm(here - self._weights[a + di, b + dj])
        um = np.nanmean(um, axis=2) if scaling == "mean" else np.nansum(um, axis=2)
        return um / um.max()
