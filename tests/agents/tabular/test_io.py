"""Loading saved tabular agents: every malformed file is refused naming the file and the array,
never with numpy's own messages or a traceback, and nothing is built from a header's sizes alone."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from oi.agents import load_agent, make_agent, preset
from oi.agents.tabular.io import expected_shapes
from oi.errors import CheckpointError
from oi.experiments.paper.problems import make_problem


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    problem = make_problem("oi/FourRooms-v0", 100)
    path = tmp_path_factory.mktemp("agent") / "agent.npz"
    make_agent(preset("oi"), problem.n_states, 4, problem.tables, seed=0).save(path)
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def _save(path: Path, arrays: dict[str, np.ndarray], **changes: np.ndarray) -> Path:
    np.savez(path, **{**arrays, **changes})
    return path


def test_weights_stored_as_strings_are_refused(tmp_path: Path, saved: dict) -> None:
    path = _save(tmp_path / "strings.npz", saved, theta=np.full(saved["theta"].shape, "x"))
    with pytest.raises(CheckpointError, match=r"strings\.npz': array 'theta' holds <U1 values"):
        load_agent(path)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_weights_that_are_not_finite_are_refused_naming_the_array(tmp_path: Path, saved: dict,
                                                                 bad: float) -> None:
    vartheta = saved["vartheta"].copy()
    vartheta[7, 2] = bad
    path = _save(tmp_path / "nan.npz", saved, vartheta=vartheta)
    with pytest.raises(CheckpointError, match=r"nan\.npz': array 'vartheta' holds 1 NaN or "
                                              r"infinite value\(s\), the first at index \(7, 2\)"):
        load_agent(path)


def test_an_action_table_out_of_range_is_refused_naming_the_file(tmp_path: Path,
                                                                 saved: dict) -> None:
    action = saved["table_action"].copy()
    state = int(np.argmax(saved["table_available"][1]))
    action[1, state] = 9
    path = _save(tmp_path / "actions.npz", saved, table_action=action)
    with pytest.raises(CheckpointError, match=rf"actions\.npz': array 'table_action' gives action "
                                              rf"9 to option 'hallway_6_2' in state {state}"):
        load_agent(path)
    floats = _save(tmp_path / "floats.npz", saved, table_action=saved["table_action"] + 0.5)
    with pytest.raises(CheckpointError, match=r"floats\.npz': array 'table_action' holds float64"):
        load_agent(floats)


def test_random_bytes_and_pickles_get_our_own_message(tmp_path: Path) -> None:
    noise = tmp_path / "noise.npz"
    noise.write_bytes(os.urandom(4096))
    with pytest.raises(CheckpointError, match=r"noise\.npz' is not a saved oi agent") as err:
        load_agent(noise)
    assert "allow_pickle" not in str(err.value)
    objects = tmp_path / "objects.npz"
    np.savez(objects, meta=np.array([{"a": 1}], dtype=object))
    with pytest.raises(CheckpointError, match=r"objects\.npz' holds Python objects") as err:
        load_agent(objects)
    assert "allow_pickle" not in str(err.value)
    folder = tmp_path / "folder.npz"
    folder.mkdir()
    with pytest.raises(CheckpointError, match="is a directory"):
        load_agent(folder)


def test_a_header_is_not_trusted_for_sizes(tmp_path: Path, saved: dict) -> None:
    meta = json.loads(str(saved["meta"]))
    meta["n_states"] = 10**12  # building the agent first would try to allocate 32 TB
    path = _save(tmp_path / "huge.npz", saved, meta=np.array(json.dumps(meta)))
    with pytest.raises(CheckpointError, match=r"huge\.npz"):
        load_agent(path)


@pytest.mark.parametrize("method", ["oi", "noint", "oc", "ac"])
def test_expected_shapes_are_the_agents_own(method: str) -> None:
    problem = make_problem("oi/FourRooms-v0", 100)
    agent = make_agent(preset(method), problem.n_states, 4, problem.tables)
    shapes = expected_shapes(agent.config, problem.n_states, 4, problem.tables.n_options)
    assert shapes == {name: value.shape for name, value in agent.arrays().items()}


def _write_declared(path: Path, arrays: dict[str, np.ndarray], declared: dict[str, tuple]) -> Path:
    """An ``.npz`` whose ``declared`` members carry a header for that shape and no data."""
    import zipfile

    with zipfile.ZipFile(path, "w") as archive:
        for key, value in arrays.items():
            with archive.open(f"{key}.npy", "w") as handle:
                np.lib.format.write_array(handle, value, allow_pickle=False)
        for key, shape in declared.items():
            with archive.open(f"{key}.npy", "w") as handle:
                np.lib.format.write_array_header_1_0(
                    handle, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return path


def test_a_declared_shape_is_checked_before_the_array_is_read(tmp_path: Path, saved: dict) -> None:
    # 80 GB declared in a file of a few kB: refused from its header, nothing allocated.
    rest = {k: v for k, v in saved.items() if k != "theta"}
    path = _write_declared(tmp_path / "bomb.npz", rest, {"theta": (10**6, 10**4)})
    with pytest.raises(CheckpointError, match=r"bomb\.npz': array 'theta' holds float64 values of "
                                              r"shape \(1000000, 10000\); expected floating-point "
                                              r"values of shape \(104, 4\)"):
        load_agent(path)


def test_arrays_the_agent_does_not_hold_are_never_read(tmp_path: Path, saved: dict) -> None:
    path = _write_declared(tmp_path / "extra.npz", saved, {"junk": (10**6, 10**4)})
    agent = load_agent(path)
    assert agent.n_states == 104


def test_integer_weights_are_refused(tmp_path: Path, saved: dict) -> None:
    path = _save(tmp_path / "ints.npz", saved, V=saved["V"].astype(np.int64))
    with pytest.raises(CheckpointError, match=r"ints\.npz': array 'V' holds int64 values .* expected "
                                              r"floating-point values"):
        load_agent(path)


def test_option_bounds_are_loaded_and_checked(tmp_path: Path, saved: dict) -> None:
    from oi.agents.tabular import OptionInterruptionAgent
    from oi.options import Option, OptionSet

    options = OptionSet([Option.one_step("left", lambda s: True, 0),
                         Option("right", lambda s: True, lambda s: 1, lambda s: s == 4)])
    agent = OptionInterruptionAgent(options.tabulate(5, 2, terminal_states=[4]), 2, seed=0)
    agent.save(tmp_path / "bounded.npz")
    loaded = load_agent(tmp_path / "bounded.npz")
    assert loaded.tables.max_steps.tolist() == [1, 0]  # a one-step option stays one-step
    with np.load(tmp_path / "bounded.npz") as data:
        arrays = {k: data[k] for k in data.files}
    path = _save(tmp_path / "negative.npz", arrays, table_max_steps=np.array([-5, 0]))
    with pytest.raises(CheckpointError, match=r"'table_max_steps' gives option 'left' the bound -5"):
        load_agent(path)
    path = _save(tmp_path / "floaty.npz", arrays, table_max_steps=np.array([1.5, 0.0]))
    with pytest.raises(CheckpointError, match=r"'table_max_steps' holds float64 values"):
        load_agent(path)


def test_a_pipe_is_refused_not_waited_on(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.npz")
    with pytest.raises(CheckpointError, match=r"pipe\.npz' is not a regular file"):
        load_agent(tmp_path / "pipe.npz")
