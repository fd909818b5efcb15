"""somalab from Python: self-organizing, model-free sensorimotor control.

The brains (DEP and the others of the registry), the bodies (the muscle arm and its objects,
the soft arm, the developmental arm, the oscillators …), the catalog's scenarios run in memory,
the self-organizing map with MiniSom's interface, the reservoir readouts, DEP-RL's controller as
a drop-in, and every body as a Gymnasium environment (``somalab/MuscleArm-v0`` …), registered on
import. See docs/python.md.
"""

from ._native import (
    Body,
    allow_large,
    Brain,
    SimulationError,
    SomalabError,
    __git_revision__,
    __version__,
)
from . import _native
from .brains import DEP
from .results import RunResult, run

__all__ = [
    "Body",
    "allow_large",
    "Brain",
    "DEP",
    "RunResult",
    "SimulationError",
    "SomalabError",
    "catalog",
    "kinds",
    "params",
    "run",
    "scenario_text",
    "__version__",
    "__git_revision__",
]


def catalog():
    """Every catalog scenario as ``{name: description}``."""
    return dict(_native.catalog_list())


def kinds(section):
    """Every kind of ``section`` (body, brain, task, analysis, figure) as ``{name: about}``."""
    return dict(_native.kinds_list(section))


def params(section, kind):
    """The parameters of ``[section] kind = kind``: a list of dicts with ``name``, ``type``,
    ``default``, ``min``/``max`` or ``choices``, ``unit`` and ``help`` (aliases carry
    ``alias_of``)."""
    return _native.params(section, kind)


def scenario_text(name):
    """The TOML text of a catalog scenario (or of a scenario file)."""
    return _native.scenario_text(name)


def _register_envs():
    try:
        from . import envs
    except ImportError:  # gymnasium is a dependency; a broken install should still import
        return
    envs.register_all()


_register_envs()
