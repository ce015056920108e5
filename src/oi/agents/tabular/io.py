"""Building a tabular agent from its config, and loading a saved one (no pickle is ever read)."""

from __future__ import annotations

import json
import math
import os
import stat
import zipfile
from typing import Any

import numpy as np

from oi.agents import registry
from oi.agents.config import AgentConfig, config_from_dict, method_of
from oi.agents.tabular.base import FORMAT, MAX_TABLE_ENTRIES, TabularAgent
from oi.errors import CheckpointError, ConfigError
from oi.options.option import MAX_ACTIONS, MAX_TABULATED_STATES, OptionTables
from oi.utils.numbers import check_integer


def _tabular_method(name: str | None, config: Any) -> registry.Method:
    """The registered tabular method ``name`` (``config``'s own where None), checked against
    ``config``'s class, with an agent class."""
    entry = registry.get(name if name is not None else method_of(config), "tabular")
    if not isinstance(config, entry.config_class):
        raise ConfigError(f"method {entry.name!r} takes a {entry.config_class.__name__}, got "
                          f"{type(config).__name__}")
    if entry.agent_class is None:
        raise ConfigError(f"method {entry.name!r} registers no agent class")
    return entry


def make_agent(config: AgentConfig, n_states: int, n_actions: int,
               tables: OptionTables | None = None, seed: int | None = None,
               method: str | None = None) -> TabularAgent:
    """The agent of the registered tabular ``method`` (None: the one ``config`` belongs to,
    :func:`oi.agents.config.method_of`); a method over given options needs their ``tables``."""
    entry = _tabular_method(method, config)
    agent: TabularAgent = entry.agent_class.build(  # type: ignore[union-attr]
        config, n_states, n_actions, tables, seed)
    agent.registered_as = entry.name
    return agent


#: The first bytes of a zip archive (an ``.npz`` file), empty or not.
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")


def expected_shapes(config: AgentConfig, n_states: int, n_actions: int,
                    n_options: int = 0, method: str | None = None) -> dict[str, tuple[int, ...]]:
    """The learned arrays of the agent ``config`` describes, by name, with their shapes
    (``n_options``: the option tables' options, methods over given options only)."""
    entry = _tabular_method(method, config)
    return entry.agent_class.array_shapes(  # type: ignore[union-attr, no-any-return]
        config, n_states, n_actions, n_options)


#: Largest ``meta`` entry (the JSON header) of a saved agent.
MAX_META_BYTES = 1024**2
#: Most options a saved Option-Interruption agent may hold.
MAX_SAVED_OPTIONS = 10_000


class _Npz:
    """A saved agent's ``.npz`` archive, read array by array: each array's header (its shape and
    type) is read and checked before its data, so a file that declares a huge array is refused
    without allocating it, and arrays the loader does not need are never read."""

    def __init__(self, path: str | os.PathLike[str], name: str) -> None:
        self.name = name
        try:
            info = os.stat(path)
        except FileNotFoundError:
            raise CheckpointError(f"no saved agent at {name!r}") from None
        except OSError as err:
            raise CheckpointError(f"cannot read {name!r}: {err.strerror or err}") from None
        if stat.S_ISDIR(info.st_mode):
            raise CheckpointError(f"{name!r} is a directory; expected a saved agent (.npz)")
        if not stat.S_ISREG(info.st_mode):
            raise CheckpointError(f"{name!r} is not a regular file (a pipe, a socket or a device); "
                                  "expected a saved agent (.npz)")
        try:
            with open(path, "rb") as handle:
                head = handle.read(4)
        except OSError as err:
            raise CheckpointError(f"cannot read {name!r}: {err.strerror or err}") from None
        if not head:
            raise CheckpointError(f"{name!r} is empty; expected a saved oi agent (.npz)")
        if head not in _ZIP_MAGIC:
            raise CheckpointError(f"{name!r} is not a saved oi agent: not an .npz (zip) archive")
        try:
            self.zip = zipfile.ZipFile(path)
            self.members = {i.filename[:-4]: i for i in self.zip.infolist()
                            if i.filename.endswith(".npy")}
        except (OSError, EOFError, zipfile.BadZipFile, ValueError) as err:
            raise CheckpointError(f"{name!r} is not a saved oi agent (.npz): {err}") from None

    def close(self) -> None:
        self.zip.close()

    def __contains__(self, key: str) -> bool:
        return key in self.members

    def header(self, key: str) -> tuple[tuple[int, ...], np.dtype[Any]]:
        """The shape and dtype array ``key`` declares (its data unread)."""
        try:
            with self.zip.open(self.members[key]) as handle:
                version = np.lib.format.read_magic(handle)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
                else:
                    shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
        except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError) as err:
            raise CheckpointError(f"{self.name!r}: array {key!r} has no valid .npy header "
                                  f"({err})") from None
        return tuple(int(n) for n in shape), dtype

    def read(self, key: str, shape: tuple[int, ...] | None, kinds: str, what: str) -> np.ndarray:
        """Array ``key``, refused before its data is read unless it declares ``shape`` (any
        shape where None) and a dtype of one of ``kinds`` (NumPy kind letters)."""
        if key not in self.members:
            raise CheckpointError(f"{self.name!r}: saved agent lacks array {key!r}"
                                  + (f" of shape {shape}" if shape is not None else ""))
        declared, dtype = self.header(key)
        if dtype.hasobject:
            raise CheckpointError(f"{self.name!r} holds Python objects (pickled data), which oi "
                                  "never loads; a saved agent holds plain arrays only")
        if dtype.kind not in kinds or (shape is not None and declared != shape):
            expected = f" of shape {shape}" if shape is not None else ""
            raise CheckpointError(f"{self.name!r}: array {key!r} holds {dtype} values of shape "
                                  f"{declared}; expected {what} values{expected}")
        try:
            with self.zip.open(self.members[key]) as handle:
                return np.lib.format.read_array(handle, allow_pickle=False)
        except (OSError, EOFError, zipfile.BadZipFile, ValueError) as err:
            raise CheckpointError(f"{self.name!r} is not a saved oi agent (.npz): {err}") from None


def _check_weights(name: str, arrays: dict[str, Any], shapes: dict[str, tuple[int, ...]]) -> None:
    """Each learned array is finite (its shape and type were checked as it was read)."""
    for key in shapes:
        value = arrays[key]
        bad = ~np.isfinite(value)
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            raise CheckpointError(f"{name!r}: array {key!r} holds {int(bad.sum())} NaN or "
                                  f"infinite value(s), the first at index {where}; a saved agent's "
                                  "weights must be finite")


def _option_tables(npz: _Npz, n_states: int, n_actions: int) -> OptionTables:
    """The saved option tables, checked as they are read: shapes, dtypes, actions in range where
    available, option bounds (``table_max_steps``, zeros in files written before it) >= 0."""
    name = npz.name
    names_shape, _ = npz.header("table_names") if "table_names" in npz else ((), None)
    if len(names_shape) != 1 or not 1 <= names_shape[0] <= MAX_SAVED_OPTIONS:
        raise CheckpointError(f"{name!r}: array 'table_names' must list 1 to {MAX_SAVED_OPTIONS} "
                              f"option names, got shape {names_shape}")
    names = npz.read("table_names", names_shape, "US", "text")
    if names.dtype.itemsize > 4096:
        raise CheckpointError(f"{name!r}: array 'table_names' holds names of {names.dtype.itemsize} "
                              "bytes; an option's name is short")
    k = names.size
    shape = (k, n_states)
    _check_size(name, 3 * k * n_states)
    available = npz.read("table_available", shape, "b", "true/false")
    finished = npz.read("table_finished", shape, "b", "true/false")
    action = np.asarray(npz.read("table_action", shape, "iu", "integer"), dtype=np.int64)
    bad = available & ((action < 0) | (action >= n_actions))
    if bad.any():
        omega, state = (int(i) for i in np.argwhere(bad)[0])
        raise CheckpointError(
            f"{name!r}: array 'table_action' gives action {int(action[omega, state])} to option "
            f"{str(names[omega])!r} in state {state}; expected an action in [0, {n_actions})")
    max_steps = np.zeros(k, dtype=np.int64)
    if "table_max_steps" in npz:
        saved = npz.read("table_max_steps", (k,), "iu", "integer")
        if (saved < 0).any():
            omega = int(np.flatnonzero(saved < 0)[0])
            raise CheckpointError(f"{name!r}: array 'table_max_steps' gives option "
                                  f"{str(names[omega])!r} the bound {int(saved[omega])}; expected "
                                  "an integer >= 0 (0: no bound)")
        max_steps = np.asarray(saved, dtype=np.int64)
    return OptionTables(tuple(str(n) for n in names), np.asarray(available, dtype=bool), action,
                        np.asarray(finished, dtype=bool), max_steps)


def _check_size(name: str, entries: int) -> None:
    if entries > MAX_TABLE_ENTRIES:
        raise CheckpointError(f"{name!r}: its header declares tables of {entries:,} entries; at most "
                              f"{MAX_TABLE_ENTRIES:,} (oi.agents.tabular.base.MAX_TABLE_ENTRIES)")


def _read_meta(npz: _Npz) -> dict[str, Any]:
    if "meta" not in npz:
        raise CheckpointError(f"{npz.name!r} has no valid oi agent header (no 'meta')")
    shape, dtype = npz.header("meta")
    if dtype.hasobject:
        raise CheckpointError(f"{npz.name!r} holds Python objects (pickled data), which oi never "
                              "loads; a saved agent holds plain arrays only")
    if shape != () or dtype.kind not in "US" or dtype.itemsize > MAX_META_BYTES:
        raise CheckpointError(f"{npz.name!r} has no valid oi agent header ('meta' is {dtype} of "
                              f"shape {shape}; expected one JSON text)")
    try:
        meta = json.loads(str(npz.read("meta", (), "US", "text")))
    except (ValueError, RecursionError) as err:
        raise CheckpointError(f"{npz.name!r} has no valid oi agent header (bad {err})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{npz.name!r} has no valid oi agent header (bad 'format')")
    return meta


def load_agent(path: str | os.PathLike[str], seed: int | None = None) -> TabularAgent:
    """Load an agent written by :meth:`TabularAgent.save` (no pickle is ever read).

    The header (``meta``) is read first; every array's declared shape and type is checked
    against what the header implies before the array is read, and arrays the agent does not hold
    are not read at all.

    Raises:
        CheckpointError: naming the file: missing, not a regular file, not an ``.npz``, pickled
            objects, a bad header, an array missing, of another shape, not floating point (the
            weights) or holding NaN or infinity, tables beyond
            :data:`~oi.agents.tabular.base.MAX_TABLE_ENTRIES`, option tables out of range.
    """
    name = os.fspath(path)
    npz = _Npz(path, name)
    try:
        meta = _read_meta(npz)
        try:
            config_dict = dict(meta["config"])
            # The method is the header's; files of the first format named it in the config only.
            method = meta.get("method", config_dict.get("method"))
            config_dict.pop("method", None)
            entry = registry.get(str(method), "tabular")
            config = config_from_dict(entry.config_class, config_dict)
            n_states = check_integer("n_states", meta["n_states"], 1, MAX_TABULATED_STATES)
            n_actions = check_integer("n_actions", meta["n_actions"], 1, MAX_ACTIONS)
        except (KeyError, ValueError, TypeError, AttributeError) as err:
            raise CheckpointError(f"{name!r} has no valid oi agent header (bad {err})") from None
        needs_tables = bool(getattr(entry.agent_class, "needs_option_tables", False))
        tables = _option_tables(npz, n_states, n_actions) if needs_tables else None
        try:
            shapes = expected_shapes(config, n_states, n_actions,
                                     tables.n_options if tables else 0, entry.name)
        except ConfigError as err:
            raise CheckpointError(f"{name!r}: {err}") from None
        _check_size(name, sum(math.prod(shape) for shape in shapes.values()))
        # Read, and checked, before the agent is built: its arrays are allocated from the sizes.
        arrays = {key: npz.read(key, shape, "f", "floating-point") for key, shape in shapes.items()}
    finally:
        npz.close()
    _check_weights(name, arrays, shapes)
    try:
        agent = make_agent(config, n_states, n_actions, tables, seed, entry.name)
    except ConfigError as err:
        raise CheckpointError(f"{name!r}: {err}") from None
    agent.load_arrays(arrays)
    return agent
