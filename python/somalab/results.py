"""``somalab.run``: a scenario run in memory, and what it returns."""

import csv
import io
import json
import os
import shutil
import tempfile
from datetime import datetime, timezone

import numpy as np

from . import _native


def _flatten(tree, prefix=""):
    """``{"pendulum": {"f_hz": {"value": …}}}`` → ``{"pendulum.f_hz": …}``."""
    out = {}
    for key, node in tree.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(node, dict) and "value" in node and "unit" in node:
            out[name] = node["value"]
        elif isinstance(node, dict):
            out.update(_flatten(node, name))
        else:
            out[name] = node
    return out


def _sets(set):
    if set is None:
        return []
    if isinstance(set, dict):
        return [f"{k}={_toml_value(v)}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return list(set)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


class RunResult:
    """Everything a run made, in memory.

    ``metrics`` maps dotted names to values (``None`` where a metric could not be computed;
    ``undefined`` says why), ``metrics_tree`` is ``metrics.json`` as a dict, ``figures`` maps
    names to PNG bytes, ``tables`` names to ``(columns, rows)``, ``documents`` names to dicts.
    A closed-loop run also has ``columns`` and ``data`` (one row per recorded tick, time first),
    ``recording`` (the same as a numpy structured array), ``matrices`` (name → ``(times,
    stack)`` with ``stack[k]`` the matrix at ``times[k]``, e.g. ``C_hat``), ``constants``,
    ``events``, ``snapshots`` and ``failure``.
    """

    def __init__(self, raw):
        self.name = raw["name"]
        self.seed = raw["seed"]
        self.scenario_toml = raw["scenario_toml"]
        self.metrics_tree = json.loads(raw["metrics_json"]) or {}
        self.metrics = _flatten(self.metrics_tree)
        self.figures = dict(raw["figures"])
        self.tables = {k: (list(c), [list(r) for r in rows]) for k, (c, rows) in raw["tables"].items()}
        self.documents = json.loads(raw["documents_json"])
        self.columns = list(raw.get("columns", []))
        self.data = raw.get("data", np.zeros((0, len(self.columns))))
        self.matrices = dict(raw.get("matrices", {}))
        self.constants = dict(raw.get("constants", {}))
        self.events = list(raw.get("events", []))
        self.snapshots = dict(raw.get("snapshots", {}))
        self.failure = raw.get("failure")
        self.analysis_error = raw.get("analysis_error")
        self.ticks = raw.get("ticks")

    @property
    def complete(self):
        """False when the simulation failed (``failure`` says where) or an analysis did."""
        return self.failure is None and self.analysis_error is None

    @property
    def undefined(self):
        """Metrics without a value, with the reason where one was given."""
        out = {}

        def walk(tree, prefix):
            for k, node in tree.items():
                name = f"{prefix}.{k}" if prefix else k
                if isinstance(node, dict) and "unit" in node and "value" in node:
                    if node["value"] is None:
                        out[name] = node.get("undefined")
                elif isinstance(node, dict):
                    walk(node, name)

        walk(self.metrics_tree, "")
        return out

    @property
    def recording(self):
        """The recording as a structured array, one field per column (``rec["t"]``, ``rec["x0"]``)."""
        dtype = np.dtype([(c, np.float64) for c in self.columns])
        out = np.empty(self.data.shape[0], dtype=dtype)
        for j, c in enumerate(self.columns):
            out[c] = self.data[:, j]
        return out

    def column(self, name):
        """One recorded column by name."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column `{name}` in the recording of {self.name}; it has {', '.join(self.columns)}") from None

    def __repr__(self):
        kind = f"{self.data.shape[0]} rows × {len(self.columns)} columns" if self.columns else "task"
        return f"RunResult({self.name!r}, seed={self.seed}, {len(self.metrics)} metrics, {kind})"

    def save(self, folder):
        """Writes the run as a run directory (manifest, scenario, metrics, record, matrices,
        events, figures, tables, documents, snapshots). The directory is written under a hidden
        temporary name beside ``folder`` and renamed into place when complete; an existing
        ``folder`` is refused, so nothing of yours is overwritten."""
        given = os.fspath(folder)
        last = os.path.basename(given.rstrip("/"))
        if last in ("", ".", ".."):
            raise ValueError(f"{given!r} names no directory of its own (not `.`, `..` or `/`); nothing was written")
        folder = os.path.abspath(given)
        # lexists: a link, even a dangling one, is the user's and is never replaced.
        if os.path.lexists(folder):
            raise FileExistsError(f"{folder} exists; save into a new directory (nothing was written)")
        parent = os.path.dirname(folder)
        os.makedirs(parent, exist_ok=True)
        # Named and owned as somalab's own partial directories (.NAME.partial-PID-NONCE with an
        # owner file), so that `somalab clean` can tell whether its process is gone.
        tmp = tempfile.mkdtemp(prefix=f".{os.path.basename(folder)}.partial-{os.getpid()}-", dir=parent)
        try:
            with open(os.path.join(tmp, _OWNER_FILE), "w", encoding="utf-8") as f:
                f.write(f"{_host_name()} {os.getpid()}\n")
            self._write(tmp)
            os.remove(os.path.join(tmp, _OWNER_FILE))
            os.rename(tmp, folder)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return folder

    def _write(self, d):
        files = []

        def put(rel, content):
            path = os.path.join(d, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            mode = "wb" if isinstance(content, bytes) else "w"
            with open(path, mode, **({} if mode == "wb" else {"newline": "", "encoding": "utf-8"})) as f:
                f.write(content)
            files.append(rel)

        put("scenario.toml", self.scenario_toml)
        put("metrics.json", json.dumps(self.metrics_tree, indent=2) + "\n")
        if self.columns:
            put("record.csv", _csv(self.columns, self.data.tolist()))
        for name, (times, stack) in {**self.matrices, **self.constants}.items():
            flat = stack.reshape(len(times), -1) if len(times) else np.zeros((0, 0))
            cols = ["t"] + [f"{name}_{i}_{j}" for i in range(stack.shape[1]) for j in range(stack.shape[2])]
            rows = [[t, *r] for t, r in zip(times.tolist(), flat.tolist())]
            put(f"matrices/{name}.csv", _csv(cols, rows))
        if self.events:
            put("events.csv", _csv(["t", "what", "detail"], [list(e) for e in self.events]))
        for name, png in self.figures.items():
            put(f"figures/{name}.png", png)
        for name, (cols, rows) in self.tables.items():
            put(f"{name}.csv", _csv(cols, rows))
        for name, doc in self.documents.items():
            put(f"{name}.json", json.dumps(doc, indent=2) + "\n")
        for name, snap in self.snapshots.items():
            put(f"snapshots/{name}.json", snap)
        manifest = {
            "somalab_version": _native.__version__,
            "git_revision": _native.__git_revision__,
            "scenario": self.name,
            "created_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "written_by": "somalab Python package (RunResult.save)",
            "seed": self.seed,
            "rng": "ChaCha8",
            "complete": self.complete,
            "failure": self.failure,
            "analysis_error": self.analysis_error,
            "files": sorted(files) + ["manifest.json"],
            # Every file written, as `somalab run --out` lists them: what lets a later run
            # replace this directory (README.md, "Reliability").
            "written": sorted(files + ["manifest.json"]),
        }
        put("manifest.json", json.dumps(manifest, indent=2) + "\n")


_OWNER_FILE = ".somalab-partial"


def _host_name():
    """This host's name as somalab's owner files give it (/proc/sys/kernel/hostname first)."""
    try:
        with open("/proc/sys/kernel/hostname", encoding="utf-8") as f:
            name = f.read().strip()
        if name:
            return name
    except OSError:
        pass
    return os.environ.get("HOSTNAME") or "localhost"


def _csv(columns, rows):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([repr(v) if isinstance(v, float) else v for v in r])
    return buf.getvalue()


def run(name, set=None, seed=None):
    """Runs a catalog scenario (or a scenario file) in memory and returns a :class:`RunResult`.

    ``set`` takes ``--set`` assignments as a dict (``{"brain.kappa": 0.2}``) or a list of
    ``"key=value"`` strings; ``seed`` overrides ``run.seed``. Nothing is written to disk
    (``RunResult.save`` writes a run directory). The interpreter lock is released while it runs.
    """
    return RunResult(_native.run_scenario(name, _sets(set), seed))
