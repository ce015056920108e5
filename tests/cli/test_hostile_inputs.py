"""Hostile command lines, as a new user would type them: each gives one line on stderr and exit
code 2, never a traceback, and is refused before any work (no file appears in the folder it runs
in, and each case takes milliseconds).

The table is generated: every numeric flag of every command with the values a user tries (0, -1,
1e20, a 20-digit integer, nan, inf, '', 'abc', a bool, a fraction), then the specific cases of
issue 14 (budgets of the deep and exploration commands, seeds and thread counts that overflow,
files that are not what they claim to be). Cases run in-process through ``oi.cli.main.main``;
a few run as real subprocesses.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from oi.cli.main import main

TWENTY_DIGITS = "99999999999999999999"
#: A guard, not a measure: a refusal takes milliseconds (the first import of torch or of the
#: compiled kernels a few seconds); a case still running after this long started real work.
GUARD_S = int(os.environ.get("OI_HOSTILE_GUARD_S", "120"))

#: Values a user tries for each kind of flag, and what the refusal must say.
REFUSED: dict[str, tuple[str, ...]] = {
    "positive": ("0", "-1", "1e20", TWENTY_DIGITS, "nan", "inf", "", "abc", "true", "1.5"),
    "count": ("-1", "1e20", TWENTY_DIGITS, "nan", "inf", "", "abc", "true", "1.5"),
    "seed": ("-1", "1e20", TWENTY_DIGITS, "-" + TWENTY_DIGITS, "nan", "inf", "", "abc", "true",
             "1.5"),
    "rate": ("0", "-1", "nan", "inf", "-inf", "", "abc", "true", "1e400"),
    "coefficient": ("-1", "-1e-300", "nan", "inf", "", "abc", "true", "1e400"),
    "metres": ("0", "-1", "nan", "inf", "", "abc", "201", "1e20"),
}

#: Every command with its numeric flags (kind), and what it needs to get as far as its numbers.
COMMANDS: dict[str, tuple[list[str], dict[str, str]]] = {
    "reproduce fourrooms": ([], {"--runs": "positive", "--episodes": "positive", "--seed": "seed",
                                 "--jobs": "positive", "--max-steps": "positive"}),
    "reproduce blocked": ([], {"--runs": "positive", "--episodes": "positive", "--seed": "seed",
                               "--jobs": "positive", "--max-steps": "positive"}),
    "reproduce exploration": ([], {"--runs": "positive", "--episodes": "positive", "--seed": "seed",
                                   "--jobs": "positive", "--max-episode-steps": "positive",
                                   "--workers": "positive", "--threads": "count", "--lr": "rate"}),
    "reproduce deployment": ([], {"--seeds": "positive", "--eval-episodes": "positive",
                                  "--jobs": "positive"}),
    "reproduce schedule": ([], {"--runs": "positive", "--episodes": "positive", "--after": "count",
                                "--ramp": "count", "--seed": "seed"}),
    "reproduce explorer": ([], {"--frames": "positive", "--eval-maps": "positive",
                                "--eval-starts": "positive", "--lookahead-maps": "count",
                                "--seed": "seed"}),
    "reproduce observations": ([], {"--seeds": "positive", "--episodes": "positive",
                                    "--eval-starts": "positive", "--seed": "seed"}),
    "bench fourrooms": ([], {"--episodes": "positive", "--repeats": "positive"}),
    "bench exploration": ([], {"--steps": "positive", "--seed": "seed", "--houses": "positive"}),
    "bench explorers": ([], {"--houses": "count", "--starts": "positive",
                             "--max-steps": "positive", "--lookahead-episodes": "count",
                             "--large-houses": "count", "--large-starts": "positive",
                             "--large-lookahead-episodes": "count", "--seed": "seed"}),
    "bench planners": ([], {"--repeats": "positive", "--labels": "count", "--k": "positive",
                            "--seed": "seed"}),
    "bench train": ([], {"--workers": "positive", "--sync-frames": "positive",
                         "--async-frames": "positive", "--rollout-steps": "positive",
                         "--threads": "count"}),
    "train fourrooms": ([], {"--episodes": "positive", "--seed": "seed", "--max-steps": "positive"}),
    "train exploration": ([], {
        "--max-episode-steps": "positive", "--workers": "positive", "--threads": "count",
        "--frames": "count", "--episodes-per-worker": "count", "--seed": "seed",
        "--checkpoint-every": "positive", "--log-every": "positive", "--rollout-steps": "positive",
        "--lr": "rate", "--gamma": "coefficient", "--entropy-coef": "coefficient",
        "--value-coef": "coefficient", "--max-grad-norm": "coefficient",
        "--termination-coef": "coefficient", "--interruption-after": "count",
        "--interruption-ramp": "count", "--checkpoint-seconds": "rate"}),
    "sweep fourrooms": ([], {"--runs": "positive", "--episodes": "positive", "--seed": "seed",
                             "--jobs": "positive", "--top": "positive", "--max-steps": "positive"}),
    "sweep file": (["{yaml}"], {"--jobs": "positive", "--top": "positive"}),
    "render exploration": ([], {"--seed": "seed", "--max-steps": "positive", "--fps": "positive",
                                "--scale": "positive"}),
    "play fourrooms": (["--agent", "{agent}"], {"--episodes": "positive", "--seed": "seed",
                                                "--max-steps": "positive"}),
    "explore": ([], {"--seed": "seed", "--max-steps": "positive", "--episodes": "positive"}),
    "generate-map": (["--out", "{tmp}/house.json"], {"--width": "metres", "--height": "metres",
                                                     "--rooms": "positive", "--seed": "seed",
                                                     "--eval-set": "positive"}),
    "eval": (["{run}"], {"--episodes": "positive", "--seed": "seed",
                         "--max-episode-steps": "positive"}),
    "ship": (["{run}"], {"--houses": "count", "--starts": "positive"}),
}


def _systematic() -> list[tuple[list[str], str]]:
    cases = []
    for command, (needed, flags) in COMMANDS.items():
        for flag, kind in flags.items():
            for value in REFUSED[kind]:
                cases.append(([*command.split(), *needed, flag, value], f"argument {flag}"))
    return cases


BIG = "1000000000000"  # 10^12: within 64 bits, beyond every budget

#: Values that pass the flag's type and are refused by the command's limits, before any work;
#: then files and names that are not what they claim to be, and the top level.
SPECIFIC: list[tuple[list[str], str]] = [
    # budgets of the deep and exploration commands (issue 14: they started work)
    (["train", "exploration", "--frames", BIG], "--frames 1,000,000,000,000 is up to"),
    (["train", "exploration", "--frames", "0", "--episodes-per-worker", BIG], "the limit is"),
    (["train", "exploration", "--workers", "300"], "--workers 300 is more than one machine runs"),
    (["train", "exploration", "--threads", "5000"], "threads must be an integer <= 1,024"),
    (["train", "exploration", "--rollout-steps", BIG], "rollout_steps must be an integer <= 8,192"),
    (["train", "exploration", "--rollout-steps", "1000"], "rollout_steps 1000 x workers 16"),
    (["train", "exploration", "--max-episode-steps", BIG], "max_episode_steps must be an integer"),
    (["train", "exploration", "--lr", "1e308"], "learning_rate must be at most 1"),
    (["train", "exploration", "--lr", "2"], "learning_rate must be at most 1"),
    (["train", "exploration", "--gamma", "1.5"], "gamma must lie in [0, 1]"),
    (["train", "exploration", "--seed", str(2**63)], "argument --seed"),
    (["train", "exploration", "--out", ""], "--out must name a folder"),
    (["train", "exploration", "--out", "{file}"], "is an existing file"),
    (["train", "exploration", "--device", "tpu"], "device must be 'cpu' or 'cuda'"),
    (["train", "exploration", "--env", ""], "env_id must name a Gymnasium environment"),
    (["train", "exploration", "--options", ""], "options must name an option library"),
    (["train", "exploration", "--map", ""], "map_name must name a map"),
    (["train", "exploration", "--observation", "x-ray"], "observation"),
    (["train", "exploration", "--agent", "ac", "--termination-coef", "1"], "setting of --agent oi"),
    (["train", "exploration", "--resume", "{tmp}/no-such-run"], "does not exist"),
    (["train", "exploration", "--resume", "{file}"], "is a file"),
    (["train", "exploration", "--resume", "{run}"], "counter 'frames' is 'lots'"),
    (["train", "exploration", "--resume", "{intrun}"], "holds torch.int64 values"),
    (["train", "exploration", "--resume", "{binrun}"], "config.json of"),
    (["reproduce", "exploration", "--runs", BIG], "the limit is 100,000,000"),
    (["reproduce", "exploration", "--episodes", BIG], "the limit is 100,000,000"),
    (["reproduce", "exploration", "--max-episode-steps", BIG], "the limit is 100,000,000"),
    (["reproduce", "exploration", "--workers", "300"], "workers must be an integer <= 256"),
    (["reproduce", "exploration", "--threads", "5000"], "threads must be an integer <= 1,024"),
    (["reproduce", "exploration", "--lr", "5"], "learning_rate must be at most 1"),
    (["reproduce", "exploration", "--out", ""], "--out must name a folder"),
    (["reproduce", "explorer", "--frames", BIG], "--frames 1,000,000,000,000 is up to"),
    (["reproduce", "explorer", "--eval-maps", "20000"], "eval_maps must be an integer <= 10,000"),
    (["reproduce", "explorer", "--eval-starts", BIG], "the limit is 100,000,000"),
    (["reproduce", "explorer", "--maps", "{tmp}/no-such-folder"], "is not a folder of map files"),
    (["reproduce", "explorer", "--maps", "{badmaps}"], "not valid JSON"),
    (["reproduce", "explorer", "--maps", "{crossmaps}"], "the contour crosses itself"),
    (["reproduce", "explorer", "--maps", "{emptydir}"], "holds no map files"),
    (["reproduce", "explorer", "--policies", ""], "--policies '' names no policy"),
    (["reproduce", "explorer", "--policies", "dqn"], "unknown policies ['dqn']"),
    (["reproduce", "explorer", "--out", ""], "--out must name a folder"),
    (["reproduce", "observations", "--seeds", BIG], "the limit is 100,000,000"),
    (["reproduce", "observations", "--episodes", BIG], "the limit is 100,000,000"),
    (["reproduce", "observations", "--eval-starts", BIG], "the limit is 100,000,000"),
    (["reproduce", "observations", "--observations", ""], "observations must be distinct and not empty"),
    (["reproduce", "observations", "--observations", "x-ray"], "observation"),
    (["reproduce", "observations", "--seed", str(2**63 - 1)], "seed must be an integer"),
    (["reproduce", "deployment", "--seeds", BIG], "--seeds at most 1000"),
    (["reproduce", "deployment", "--eval-episodes", BIG], "--eval-episodes at most 100000"),
    (["reproduce", "deployment", "--tasks", ""], "--tasks ''"),
    (["reproduce", "deployment", "--tasks", "pong"], "--tasks 'pong'"),
    (["reproduce", "deployment", "--out", ""], "--out must name a folder"),
    (["reproduce", "schedule", "--runs", BIG], "is more than the 10,000,000 episodes"),
    (["reproduce", "schedule", "--out", ""], "--out must name a folder"),
    (["reproduce", "fourrooms", "--runs", BIG], "the limit is 1,000,000,000"),
    (["reproduce", "fourrooms", "--episodes", BIG], "the limit is 1,000,000,000"),
    (["reproduce", "fourrooms", "--max-steps", BIG], "--max-steps 1,000,000,000,000 is beyond"),
    (["reproduce", "fourrooms", "--methods", ""], "--methods needs at least one"),
    (["reproduce", "fourrooms", "--methods", "oi,oi"], "more than once"),
    (["reproduce", "fourrooms", "--methods", "dqn"], "unknown method 'dqn'"),
    (["reproduce", "fourrooms", "--slip", "ice"], "slip"),
    (["reproduce", "fourrooms", "--preset", "turbo"], "unknown preset 'turbo'"),
    (["reproduce", "fourrooms", "--set", "lr_meta=1"], "--set takes METHOD.FIELD=VALUE"),
    (["reproduce", "fourrooms", "--set", "oi.lr_meta=abc"], "lr_meta must be a number, got 'abc'"),
    (["reproduce", "fourrooms", "--set", "oi.lr_meta=nan"], "lr_meta must be a finite number"),
    (["reproduce", "fourrooms", "--set", "oi.lr_meta=-1"], "lr_meta must be a finite number >= 0"),
    (["reproduce", "fourrooms", "--set", "oi.temperature=0"], "temperature must be a finite number"),
    (["reproduce", "fourrooms", "--set", "oi.gamma=2"], "gamma must lie in [0, 1]"),
    (["reproduce", "fourrooms", "--set", "oi.meta_update=sometimes"], "meta_update must be one of"),
    (["reproduce", "fourrooms", "--set", "oc.n_options=100000"], "n_options must be an integer <= 1,024"),
    (["reproduce", "fourrooms", "--set", "oi.interruption=maybe"], "interruption is fixed by the method"),
    (["reproduce", "fourrooms", "--set", "ac.lr_bogus=1"], "unknown setting 'lr_bogus'"),
    (["reproduce", "fourrooms", "--out", ""], "--out must name a folder"),
    (["reproduce", "fourrooms", "--out", "{file}"], "is an existing file"),
    (["reproduce", "fourrooms", "--out", "{file}/sub"], "which is a file"),
    (["reproduce", "blocked", "--runs", BIG], "the limit is 1,000,000,000"),
    (["reproduce", "blocked", "--out", ""], "--out must name a folder"),
    (["bench", "fourrooms", "--episodes", BIG], "the limit is"),
    (["bench", "fourrooms", "--repeats", BIG], "the limit is"),
    (["bench", "fourrooms", "--slip", "ice"], "slip"),
    (["bench", "exploration", "--steps", BIG], "the limit is 100,000,000"),
    (["bench", "exploration", "--houses", BIG], "the limit is 100,000,000"),
    (["bench", "explorers", "--houses", "20000"], "--houses 20,000: the evaluation set has"),
    (["bench", "explorers", "--starts", BIG], "the limit is 100,000,000"),
    (["bench", "explorers", "--max-steps", BIG], "--max-steps 1,000,000,000,000 is beyond"),
    (["bench", "explorers", "--out", ""], "--out must name a file"),
    (["bench", "explorers", "--out", "{tmp}"], "is a folder"),
    (["bench", "train", "--workers", "300"], "workers must be an integer <= 256"),
    (["bench", "train", "--sync-frames", BIG], "the limit is 100,000,000"),
    (["bench", "train", "--async-frames", BIG], "the limit is 100,000,000"),
    (["bench", "train", "--rollout-steps", BIG], "rollout_steps must be an integer <= 8,192"),
    (["bench", "train", "--threads", "5000"], "threads must be an integer <= 1,024"),
    (["train", "fourrooms", "--episodes", BIG], "is beyond the limit of 10,000,000 episodes"),
    (["train", "fourrooms", "--max-steps", BIG], "is beyond the limit of 100,000 steps"),
    (["train", "fourrooms", "--method", "dqn"], "unknown method 'dqn'"),
    (["train", "fourrooms", "--env", "CartPole-v1"], "CartPole-v1"),
    (["train", "fourrooms", "--set", "oi.lr_meta=inf"], "lr_meta must be a finite number"),
    (["train", "fourrooms", "--save", ""], "--save must name a file"),
    (["train", "fourrooms", "--save", "{tmp}"], "is a folder"),
    (["train", "fourrooms", "--save", "{fifo}"], "is not a regular file"),
    (["train", "fourrooms", "--save", "{file}/agent.npz"], "which is a file"),
    (["sweep", "fourrooms"], "--grid"),
    (["sweep", "fourrooms", "--grid", ""], "--grid"),
    (["sweep", "fourrooms", "--grid", "lr_meta=abc"], "lr_meta must be a number, got 'abc'"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1,nan"], "lr_meta must be a finite number"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1", "--runs", BIG], "the limit is"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1", "--method", "dqn"], "dqn"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1", "--out", ""], "--out must name a file"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1", "--tune-dir", ""], "--tune-dir must name a folder"),
    (["sweep", "file", "{tmp}/no-such.yaml"], "does not exist"),
    (["sweep", "file", "{binary}"], "is not UTF-8 text"),
    (["sweep", "file", "{fifo_yaml}"], "is not a regular file"),
    (["sweep", "file", "{tmp}"], "is not a regular file"),
    (["sweep", "file", "{file}"], "expected a .yaml, .yml or .toml file"),
    (["sweep", "file", "{empty_yaml}"], "expected a mapping"),
    (["sweep", "file", "{list_yaml}"], "expected a mapping"),
    (["sweep", "file", "{huge_grid}"], "the grid has 1,000,000 points; at most 10,000"),
    (["sweep", "file", "{deep_frames}"], "total_frames must be an integer <= 100,000,000"),
    (["sweep", "file", "{deep_total}"], "100 grid points x 10 seeds is up to 1,000,000,000"),
    (["sweep", "file", "{bad_seeds}"], "seeds must be an integer >= 1"),
    (["sweep", "file", "{bool_seed}"], "seed must be an integer"),
    (["sweep", "file", "{yaml}", "--out", ""], "--out must name a folder"),
    (["render", "exploration", "--out", "{tmp}/episode.txt"], "expected a file ending in .gif or .mp4"),
    (["render", "exploration", "--fps", "1000"], "fps must be an integer <= 100"),
    (["render", "exploration", "--max-steps", BIG], "is beyond the largest step cap"),
    (["render", "exploration", "--scale", BIG], "--scale"),
    (["render", "exploration", "--map", "atlantis"], "unknown map 'atlantis'"),
    (["render", "exploration", "--policy", "oi"], "--policy oi needs --run"),
    (["render", "exploration", "--out", ""], "expected a file ending in .gif or .mp4"),
    (["play", "fourrooms", "--agent", "{fifo}"], "is not a regular file"),
    (["play", "fourrooms", "--agent", "{tmp}/none.npz"], "no saved agent"),
    (["play", "fourrooms", "--agent", "{tmp}"], "is a directory"),
    (["play", "fourrooms", "--agent", "{binary}"], "not an .npz (zip) archive"),
    (["play", "fourrooms", "--agent", "{bomb}"], "array 'theta' holds float64 values of shape"),
    (["play", "fourrooms", "--agent", "{many_states}"], "n_states must be an integer <= 10,000,000"),
    (["play", "fourrooms", "--agent", "{int_weights}"], "expected floating-point values"),
    (["play", "fourrooms", "--agent", "{bad_bounds}"], "'table_max_steps'"),
    (["play", "fourrooms", "--agent", "{frozen}"], "was trained on 16 states"),
    (["play", "fourrooms", "--agent", "{agent}", "--episodes", BIG], "is beyond the limit"),
    (["play", "fourrooms", "--agent", "{agent}", "--max-steps", BIG], "is beyond the limit"),
    (["explore", "--episodes", BIG], "the limit is 100,000,000"),
    (["explore", "--max-steps", BIG], "is beyond the largest step cap"),
    (["explore", "--map", "atlantis"], "unknown map 'atlantis'"),
    (["explore", "--map", "{cross}"], "the contour crosses itself"),
    (["explore", "--map", "{inverted}"], "field 'bbox' has min"),
    (["explore", "--map", "{fifo_json}"], "is not a regular file"),
    (["explore", "--maps", "{tmp}/no-such-folder"], "not a folder"),
    (["explore", "--out", ""], "--out must name a file"),
    (["explore", "--out", "{tmp}"], "is a folder"),
    (["explore", "--out", "{fifo_json}"], "is not a regular file"),  # not /dev/null: an unpatched
    # tree would rename its JSON onto it (as root: /dev/null becomes a regular file)
    (["explore", "--policy", "oi"], "--policy oi needs --run"),
    (["explore", "--policy", "oi", "--run", ""], "--policy oi needs --run"),
    (["explore", "--run", ""], "--run, --sample and --trust-code go with --policy oi"),
    (["explore", "--map", ""], "map"),
    (["explore", "--maps", ""], "maps"),
    (["render", "exploration", "--map", ""], "map"),
    (["train", "fourrooms", "--env", ""], "''"),
    (["train", "fourrooms", "--slip", ""], "slip"),
    (["train", "fourrooms", "--preset", ""], "unknown preset ''"),
    (["reproduce", "fourrooms", "--address", ""], "--address"),
    (["explore", "--run", "{run}"], "--run, --sample and --trust-code go with --policy oi"),
    (["generate-map", "--out", "{tmp}/h.json", "--rooms", BIG], "--rooms 1000000000000"),
    (["generate-map", "--out", "{tmp}/h.json", "--width", "1e400"], "argument --width"),
    (["generate-map", "--out", "{tmp}/h", "--eval-set", BIG], "evaluation set size must be in"),
    (["generate-map", "--out", ""], "--out must name a file"),
    (["generate-map", "--out", "{tmp}/h.json", "--png", ""], "--png must name a file"),
    (["eval", "{tmp}/no-such-run"], "does not exist"),
    (["ship", "{tmp}/no-such-run"], "does not exist"),
    (["ship", "{file}"], "is a file"),
    (["ship", "{run}", "--training", "[1]"], "--training must be a JSON object"),
    (["ship", "{run}", "--training", "labels: 1"], "is not JSON"),
    (["ship", "{run}", "--houses", "10001"], "the evaluation set has 10,000 houses"),
    (["ship", "{run}", "--starts", BIG], "the limit is 100,000,000"),
    (["explore", "--policy", "learned", "--run", "{run}"], "--run and --trust-code go with --policy oi"),
    (["explore", "--policy", "frontier", "--sample"], "--sample also with --policy learned"),
    (["eval", "{run}"], "counter 'frames' is 'lots'"),
    (["eval", "{intrun}"], "holds torch.int64 values"),
    (["eval", "{run}", "--episodes", BIG], "the limit is 100,000,000"),
    (["eval", "{run}", "--max-episode-steps", BIG], "is beyond the limit of 1,000,000"),
    (["eval", "{goodrun}", "--maps", "{badmaps}"], "not valid JSON"),
    (["eval", "{goodrun}", "--map", "{cross}"], "the contour crosses itself"),
    (["eval", "{goodrun}", "--map", "atlantis"], "unknown map 'atlantis'"),
    (["eval", "{goodrun}", "--map", "studio", "--maps", "{badmaps}"], "give --map or --maps"),
    # the top level
    ([], "the following arguments are required"),
    (["fly"], "invalid choice: 'fly'"),
    (["reproduce"], "the following arguments are required"),
    (["reproduce", "table2"], "invalid choice: 'table2'"),
    (["train", "exploration", "--frames"], "expected one argument"),
    (["train", "exploration", "--no-such-flag"], "unrecognized arguments"),
    (["explore", "--policy", "teleport"], "invalid choice: 'teleport'"),
]

CASES = _systematic() + SPECIFIC


def test_the_table_is_large() -> None:
    assert len(CASES) >= 300
    assert len({" ".join(argv) for argv, _ in CASES}) == len(CASES)  # no case twice


def _write_npz(path: Path, arrays: dict[str, np.ndarray], declared: dict[str, tuple] | None = None) -> None:
    """An ``.npz`` whose ``declared`` members have a header for that shape and no data."""
    with zipfile.ZipFile(path, "w") as archive:
        for key, value in arrays.items():
            with archive.open(f"{key}.npy", "w") as handle:
                np.lib.format.write_array(handle, value, allow_pickle=False)
        for key, shape in (declared or {}).items():
            with archive.open(f"{key}.npy", "w") as handle:
                header = {"descr": "<f8", "fortran_order": False, "shape": shape}
                np.lib.format.write_array_header_1_0(handle, header)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The files the cases name: {placeholder: path}."""
    import gymnasium as gym
    import torch

    from oi.agents.config import OptionInterruptionConfig
    from oi.agents.deep.config import RunConfig, agent_config
    from oi.agents.deep.network import build_network
    from oi.agents.tabular import OptionInterruptionAgent
    from oi.envs.registration import register_envs
    from oi.experiments.paper.problems import make_problem
    from oi.runners.checkpoint import save_checkpoint
    from oi.runners.run_folder import config_document

    register_envs()
    root = tmp_path_factory.mktemp("hostile")
    out: dict[str, str] = {"tmp": str(root)}
    (root / "file.txt").write_text("hello")
    out["file"] = str(root / "file.txt")
    (root / "binary.yaml").write_bytes(bytes(range(256)) * 4)
    out["binary"] = str(root / "binary.yaml")
    for name in ("fifo", "fifo_yaml", "fifo_json"):
        suffix = {"fifo": ".npz", "fifo_yaml": ".yaml", "fifo_json": ".json"}[name]
        os.mkfifo(root / f"{name}{suffix}")
        out[name] = str(root / f"{name}{suffix}")
    sweep = {"experiment": "fourrooms", "method": "oi", "episodes": 10, "grid": {"lr_meta": [1.0]}}
    yamls = {
        "yaml": json.dumps(sweep),
        "empty_yaml": "",
        "list_yaml": "- 1\n- 2\n",
        "huge_grid": json.dumps({**sweep, "grid": {"lr_meta": list(range(1000)),
                                                   "lr_critic": list(range(1000))}}),
        "deep_frames": json.dumps({"experiment": "exploration", "agent": "ac",
                                   "settings": {"total_frames": 10**12},
                                   "grid": {"learning_rate": [1e-4]}}),
        "deep_total": json.dumps({"experiment": "exploration", "agent": "ac", "seeds": 10,
                                  "settings": {"total_frames": 10**6},
                                  "grid": {"learning_rate": [1e-5 * (k + 1) for k in range(100)]}}),
        "bad_seeds": json.dumps({**sweep, "seeds": 0}),
        "bool_seed": json.dumps({**sweep, "seed": True}),
    }
    for name, text in yamls.items():
        (root / f"{name}.yaml").write_text(text)
        out[name] = str(root / f"{name}.yaml")
    # maps
    square = [[0, 0], [6, 0], [6, 6], [0, 6]]
    (root / "cross.json").write_text(json.dumps({"verts": [[0, 0], [6, 6], [6, 0], [0, 6]]}))
    out["cross"] = str(root / "cross.json")
    (root / "inverted.json").write_text(json.dumps({"verts": square,
                                                    "bbox": {"min": [6, 6], "max": [0, 0]}}))
    out["inverted"] = str(root / "inverted.json")
    for folder, content in (("badmaps", "{not json"), ("crossmaps", None)):
        (root / folder).mkdir()
        if content is None:
            (root / folder / "a.json").write_text((root / "cross.json").read_text())
        else:
            (root / folder / "a.json").write_text(content)
        out[folder] = str(root / folder)
    (root / "emptydir").mkdir()
    out["emptydir"] = str(root / "emptydir")
    # saved tabular agents
    problem = make_problem("oi/FourRooms-v0", 100)
    agent = OptionInterruptionAgent(problem.tables, 4, OptionInterruptionConfig(), seed=0)
    agent.save(root / "agent.npz")
    out["agent"] = str(root / "agent.npz")
    with np.load(root / "agent.npz") as data:
        saved = {k: data[k] for k in data.files}
    meta = json.loads(str(saved["meta"]))
    _write_npz(root / "bomb.npz", {k: v for k, v in saved.items() if k != "theta"},
               {"theta": (10**6, 10**4)})
    out["bomb"] = str(root / "bomb.npz")
    _write_npz(root / "many_states.npz", {**saved, "meta": np.array(json.dumps(
        {**meta, "n_states": 10**9}))})
    out["many_states"] = str(root / "many_states.npz")
    _write_npz(root / "int_weights.npz", {**saved, "V": saved["V"].astype(np.int64)})
    out["int_weights"] = str(root / "int_weights.npz")
    bounds = np.full(saved["table_names"].shape, -3, dtype=np.int64)
    _write_npz(root / "bad_bounds.npz", {**saved, "table_max_steps": bounds})
    out["bad_bounds"] = str(root / "bad_bounds.npz")
    frozen = gym.make("FrozenLake-v1")
    tables = primitive_moves_for(frozen)
    OptionInterruptionAgent(tables, 4, seed=0).save(root / "frozen.npz")
    out["frozen"] = str(root / "frozen.npz")
    # deep run folders: bad counters, integer weights, a binary config.json
    deep = agent_config("oi")
    run = RunConfig(map_name="studio", workers=2, total_frames=100)
    net = build_network(deep, 4, (80, 80))
    for name, model, counters in (
        ("run", net.state_dict(), {"frames": "lots", "updates": 0, "episodes": [0, 0]}),
        ("goodrun", net.state_dict(), {"frames": 0, "updates": 0, "episodes": [0, 0]}),
        ("intrun", {k: v.long() for k, v in net.state_dict().items()},
         {"frames": 0, "updates": 0, "episodes": [0, 0]}),
    ):
        folder = root / name
        folder.mkdir()
        (folder / "config.json").write_text(json.dumps(config_document(deep, run)))
        save_checkpoint(folder / "checkpoint.pt", agent="oi", config=config_document(deep, run),
                        model=model, optimizer={}, counters=counters)
        out[name] = str(folder)
    (root / "binrun").mkdir()
    (root / "binrun" / "config.json").write_bytes(b"\xff\xfe\x00garbage")
    (root / "binrun" / "checkpoint.pt").write_bytes(b"")
    out["binrun"] = str(root / "binrun")
    del torch
    return out


def primitive_moves_for(env):  # type: ignore[no-untyped-def]
    """FrozenLake's four moves as one-step options, tabulated from the env's own sizes."""
    from oi.options import Option, OptionSet

    options = OptionSet([Option.one_step(f"move{a}", lambda s: True, a) for a in range(4)])
    return options.tabulate(int(env.observation_space.n), int(env.action_space.n))


def _fill(argv: list[str], files: dict[str, str]) -> list[str]:
    return [a.format(**files) if "{" in a else a for a in argv]


@pytest.mark.parametrize(("argv", "needle"), CASES, ids=[" ".join(a) or "(none)" for a, _ in CASES])
def test_hostile_command_line_is_one_line_exit_2_and_no_work(
    argv: list[str], needle: str, files: dict[str, str], tmp_path: Path,
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)  # default outputs (results/..., runs/, agent.npz) land here
    args = _fill(argv, files)

    def started_work(*_: object) -> None:
        raise AssertionError(f"{args} was not refused: it ran for {GUARD_S} s")

    previous = signal.signal(signal.SIGALRM, started_work)
    signal.alarm(GUARD_S)  # a case that slipped through fails here, not after the whole run
    try:
        code = main(args)
    except SystemExit as stop:
        code = stop.code
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, (args, err)
    assert len(lines) == 1 and lines[0].startswith("oi: error: "), (args, err)
    assert "Traceback" not in err
    assert needle in lines[0], (args, lines[0])
    assert list(tmp_path.iterdir()) == [], f"{args} wrote {list(tmp_path.iterdir())}"


@pytest.mark.parametrize(("argv", "needle"), [
    (["train", "exploration", "--seed", TWENTY_DIGITS], "argument --seed"),
    (["sweep", "file", "{binary}"], "is not UTF-8 text"),
    (["play", "fourrooms", "--agent", "{fifo}"], "is not a regular file"),
    (["train", "exploration", "--resume", "{run}"], "counter 'frames' is 'lots'"),
])
def test_as_a_real_process_too(argv: list[str], needle: str, files: dict[str, str],
                               tmp_path: Path) -> None:
    result = subprocess.run([sys.executable, "-m", "oi.cli.main", *_fill(argv, files)],
                            capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and needle in result.stderr, result.stderr
    assert result.stdout == "" and list(tmp_path.iterdir()) == []
