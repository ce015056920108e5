"""Checkpoints: atomic save, weights-only load, clear errors."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import torch

from oi.agents.deep.network import OptionInterruptionNet
from oi.errors import CheckpointError
from oi.runners.checkpoint import checkpoint_config, load_checkpoint, save_checkpoint


class Payload:
    """An arbitrary object; weights-only loading must refuse it."""


def save(path: Path, agent: str = "oi") -> OptionInterruptionNet:
    net = OptionInterruptionNet()
    opt = torch.optim.Adam(net.parameters())
    save_checkpoint(
        path,
        agent=agent,
        config={"seed": 3},
        model=net.state_dict(),
        optimizer=opt.state_dict(),
        counters={"frames": 10, "updates": 2, "episodes": [1, 0]},
        generator=torch.Generator().manual_seed(1).get_state(),
    )
    return net


def test_round_trip(tmp_path: Path) -> None:
    net = save(tmp_path / "checkpoint.pt")
    state = load_checkpoint(tmp_path, expected_agent="oi")
    fresh = OptionInterruptionNet()
    fresh.load_state_dict(state["model"])
    for a, b in zip(net.parameters(), fresh.parameters(), strict=True):
        assert torch.equal(a, b)
    assert state["counters"] == {"frames": 10, "updates": 2, "episodes": [1, 0]}
    assert checkpoint_config(state) == {"seed": 3}
    assert not list(tmp_path.glob(".*tmp"))  # no temporary file left behind


def test_checkpoint_of_another_agent(tmp_path: Path) -> None:
    save(tmp_path / "checkpoint.pt", agent="oi")
    with pytest.raises(CheckpointError, match="holds agent 'oi'; expected 'ac'"):
        load_checkpoint(tmp_path / "checkpoint.pt", expected_agent="ac")


def test_missing_and_malformed(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint(tmp_path / "nope.pt")
    for name, content in (("bad.pt", b"not a checkpoint"), ("hi.pt", b"hi\n")):
        (tmp_path / name).write_bytes(content)
        with pytest.raises(CheckpointError, match="not a readable torch checkpoint") as info:
            load_checkpoint(tmp_path / name)
        assert "\n" not in str(info.value)  # the command line prints it as one line
    truncated = tmp_path / "truncated.pt"
    save(truncated)
    truncated.write_bytes(truncated.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="not a readable torch checkpoint") as info:
        load_checkpoint(truncated)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_arbitrary_objects_are_never_unpickled(tmp_path: Path) -> None:
    path = tmp_path / "evil.pt"
    with path.open("wb") as handle:
        torch.save({"format": 1, "payload": Payload()}, handle, pickle_module=pickle)
    with pytest.raises(CheckpointError, match="objects other than tensors") as info:
        load_checkpoint(path)
    # torch's own message spans several lines with colour codes; ours is one plain line.
    assert "\n" not in str(info.value) and "\x1b" not in str(info.value)
    assert "Payload" in str(info.value)


def test_ctrl_c_during_a_checkpoint_write_is_reported_as_the_interrupt(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Seen with Ctrl-C on ``oi train --mode async``: torch.save interrupted mid-record raises
    ``RuntimeError: [enforce fail at inline_container.cc:672] . unexpected pos`` on closing its
    zip writer, which hid the KeyboardInterrupt behind a traceback."""
    import oi.runners.checkpoint as checkpoint_module

    path = tmp_path / "checkpoint.pt"
    save(path)
    before = path.read_bytes()

    def interrupted_save(obj: object, handle: object) -> None:
        handle.write(b"partial")  # type: ignore[attr-defined]
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos")  # noqa: B904

    monkeypatch.setattr(checkpoint_module.torch, "save", interrupted_save)
    with pytest.raises(KeyboardInterrupt):
        save(path)
    assert path.read_bytes() == before  # the previous checkpoint is intact


def test_nan_weights_or_optimiser_state_are_refused_naming_the_tensor(tmp_path: Path) -> None:
    net = OptionInterruptionNet()
    name = next(iter(net.state_dict()))
    weights = net.state_dict()
    weights[name] = weights[name].clone()
    weights[name].view(-1)[0] = float("nan")
    save_checkpoint(tmp_path / "nan.pt", agent="oi", config={}, model=weights, optimizer={},
                    counters={"frames": 0, "updates": 0, "episodes": []})
    with pytest.raises(CheckpointError, match=rf"nan\.pt'.*model tensor '{name}' holds 1 NaN"):
        load_checkpoint(tmp_path / "nan.pt")
    opt = torch.optim.Adam(net.parameters())
    sum(p.sum() for p in net.parameters()).backward()  # any gradient fills Adam's state
    opt.step()
    state = opt.state_dict()
    state["state"][0]["exp_avg"][...] = float("inf")
    save_checkpoint(tmp_path / "inf.pt", agent="oi", config={}, model=net.state_dict(),
                    optimizer=state, counters={"frames": 0, "updates": 0, "episodes": []})
    with pytest.raises(CheckpointError, match=r"optimiser state 'state\.0\.exp_avg' holds"):
        load_checkpoint(tmp_path / "inf.pt")


@pytest.mark.parametrize(("counters", "needle"), [
    ({"frames": "lots", "updates": 0, "episodes": [0]}, "counter 'frames' is 'lots'"),
    ({"frames": -5, "updates": 0, "episodes": [0]}, "counter 'frames' is -5"),
    ({"frames": 0, "updates": True, "episodes": [0]}, "counter 'updates' is True"),
    ({"frames": 0, "updates": 0, "episodes": [0, -1]}, "counter 'episodes' is [0, -1]"),
    ({"frames": 0, "updates": 0, "episodes": "many"}, "counter 'episodes' is many"),
    ({"frames": 0, "updates": 0}, "counter 'episodes' is None"),
    ([1, 2, 3], "'counters' must be a dict"),
])
def test_bad_counters_are_refused_naming_the_counter(tmp_path: Path, counters: object,
                                                     needle: str) -> None:
    net = OptionInterruptionNet()
    save_checkpoint(tmp_path / "c.pt", agent="oi", config={}, model=net.state_dict(), optimizer={},
                    counters=counters)  # type: ignore[arg-type]
    with pytest.raises(CheckpointError, match=r"c\.pt'") as err:
        load_checkpoint(tmp_path / "c.pt")
    assert needle in str(err.value)


def test_integer_weights_and_a_bad_generator_are_refused(tmp_path: Path) -> None:
    net = OptionInterruptionNet()
    counters = {"frames": 0, "updates": 0, "episodes": [0]}
    ints = {k: v.long() for k, v in net.state_dict().items()}
    save_checkpoint(tmp_path / "i.pt", agent="oi", config={}, model=ints, optimizer={},
                    counters=counters)
    with pytest.raises(CheckpointError, match=r"model tensor '.*' holds torch.int64 values"):
        load_checkpoint(tmp_path / "i.pt")
    save_checkpoint(tmp_path / "g.pt", agent="oi", config={}, model=net.state_dict(), optimizer={},
                    counters=counters, generator=torch.zeros(3))
    with pytest.raises(CheckpointError, match=r"'generator' must be a generator's state"):
        load_checkpoint(tmp_path / "g.pt")


def test_a_resume_refuses_counters_and_optimiser_state_that_do_not_fit_the_run(tmp_path: Path) -> None:
    import json

    from oi.agents.deep.config import RunConfig, agent_config
    from oi.agents.deep.network import build_network
    from oi.runners.run_folder import config_document
    from oi.runners.train import resume

    agent, run = agent_config("oi"), RunConfig(map_name="studio", workers=2, total_frames=100)
    net = build_network(agent, 4, (80, 80))
    other = torch.optim.Adam(torch.nn.Linear(3, 3).parameters())
    torch.nn.Linear(3, 3)(torch.zeros(1, 3)).sum().backward()
    for name, counters, optimizer, needle in (
        ("workers", {"frames": 0, "updates": 0, "episodes": [0, 0, 0]}, {}, "has 3 entries; the run "
         "has 2 workers"),
        ("adam", {"frames": 0, "updates": 0, "episodes": [0, 0]}, other.state_dict(),
         "its optimiser state does not fit the network"),
    ):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "config.json").write_text(json.dumps(config_document(agent, run)))
        save_checkpoint(folder / "checkpoint.pt", agent="oi", config=config_document(agent, run),
                        model=net.state_dict(), optimizer=optimizer, counters=counters)
        with pytest.raises(CheckpointError, match=needle):
            resume(folder, show_progress=False)
