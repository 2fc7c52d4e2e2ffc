"""vmfer from Python: its plugins, replay samplers and replay buffer.

The compiled module ``vmfer._vmfer`` is the program's own host library
(host/core): plugins are found, loaded and validated as ``vmfer`` does it,
parameters are checked against each plugin's schema as a TOML table is, and
errors carry the program's messages. Arrays cross through the buffer
protocol: NumPy arrays in and out, PyTorch through ``torch.from_numpy`` and
``Tensor.numpy()``. docs/python.md shows each piece.
"""

from collections import namedtuple
import os

from . import _vmfer
from ._vmfer import ConfigError, RunError
from ._sampler import Draw, Sampler
from ._replay import Batch, ReplayBuffer

__version__ = _vmfer.version

__all__ = [
    "Batch",
    "ConfigError",
    "Draw",
    "PluginInfo",
    "ReplayBuffer",
    "RunError",
    "Sampler",
    "builtin_dir",
    "describe",
    "plugins",
    "refusals",
    "search_path",
]

#: One plugin as ``vmfer plugins`` prints it.
PluginInfo = namedtuple("PluginInfo", "kind id version library offers needs")


def _paths(paths):
    """Explicit plugin paths (folders or library files) as a list of str."""
    if paths is None:
        return []
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return [os.fspath(p) for p in paths]


def plugins(paths=None):
    """Every plugin found: a list of PluginInfo (kind, id, version, library,
    offers, needs), environments, then algorithms, then samplers.

    The search path is the program's: the built-in folder (next to the
    package, see builtin_dir()), the per-user folder, ``paths`` (folders or
    library files), then the folders of ``VMFER_PLUGIN_PATH``; the first
    library to offer an id keeps it. Libraries that fail validation are
    left out and listed by refusals().
    """
    return [
        PluginInfo(d["kind"], d["id"], d["version"], d["library"],
                   tuple(d["offers"]), tuple(d["needs"]))
        for d in _vmfer._plugins(_paths(paths))
    ]


def describe(id, paths=None):
    """The schema of plugin ``id`` (or of the host tables "run" and
    "replay") as a dict: kind, id, name, version, description, library,
    offers, needs, and params, a list of dicts with name, type, type_text
    (as ``vmfer describe`` prints it), default, default_text, doc, min, max
    and choices. Raises ConfigError, naming the closest id, for an unknown
    one."""
    return _vmfer._describe(id, _paths(paths))


def builtin_dir():
    """The folder of built-in plugins: relative to the package's compiled
    module, build-tree and installed layouts alike."""
    return _vmfer._builtin_dir()


def search_path(paths=None):
    """The folders and files searched for plugins, in order."""
    return _vmfer._search_path(_paths(paths))


def refusals():
    """"file: reason" for every library the loader refused so far."""
    return list(_vmfer._refusals())
