"""Fig. 6 of the paper: average episode length per episode, Option-Interruption versus AC.

Both agents train on one map with the same workers and seed; the curve of an agent is, for each
episode index ``k``, the length of every worker's ``k``-th episode averaged over the workers (and
over ``runs`` independent seeds). The paper reports the largest distance between the curves:
143 steps at the 14th episode.

With several runs per agent the figure gives, per episode, the mean over runs with a 95%
Student-t interval over the runs' curves, and the largest gap with a Welch interval (the two
agents' runs are independent); the episode of the largest gap is picked from the same curves, so
its interval is optimistic about the gap's size. Each agent may train at its own learning rate
(``oi_learning_rate``, ``ac_learning_rate``: the rates a sweep chose for each). A run that was
interrupted continues where its last checkpoint left it when the experiment is started again.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from oi.agents.deep.config import RunConfig, agent_config, check_segment, effective_optimizer
from oi.experiments.budget import check_frames
from oi.experiments.stats import gap_interval, mean_band
from oi.runners.metrics import read_episodes
from oi.utils.atomic import save_figure, write_json, write_text
from oi.utils.numbers import MAX_SEED, check_integer, plain_fields

#: What the paper reports for Fig. 6 (Sec. IV-B).
PAPER_LARGEST_GAP = {"steps": 143, "episode": 14}


@dataclass(frozen=True)
class Fig6Config:
    """Size of the Fig. 6 experiment.

    Attributes:
        episodes: Episodes per worker (the x axis).
        workers: Workers per run (the paper: 16).
        mode: ``"sync"`` (A2C, the default for speed on CPUs) or ``"async"`` (A3C, the paper's).
        runs: Independent seeds per agent, averaged.
        seed: Master seed of run 0 (run ``r`` uses ``seed + r``).
        map_name: The one map both agents train on ("small", the built-in studio: on the larger
            default apartment neither untrained agent covers the map within the step cap, so
            both curves would sit at the cap for the first episodes).
        max_episode_steps: Step cap of an episode.
        threads: Torch threads of the sync learner (0: all cores).
        device: ``"cpu"`` or ``"cuda"``.
        learning_rate: Adam step size of both agents per A2C update (None: the agents' default,
            2.5e-4, tuned for A2C). It means the same in both modes: in async mode each of the
            ``workers`` A3C workers steps with ``learning_rate / workers``.
        oi_learning_rate: Option-Interruption's step size, in place of ``learning_rate``.
        ac_learning_rate: AC's step size, in place of ``learning_rate``.

    In async mode (A3C, ``--paper``) each of the ``workers`` Hogwild workers applies its own
    update, ``workers`` times more updates per frame than A2C; every runner then steps with
    :func:`oi.agents.deep.config.effective_optimizer`: the learning rate divided by ``workers``
    and Adam's decays ``β ** (1 / workers)``. At A2C's settings AC collapsed into walking into
    walls (entropy 1.39 → 0.0001 in 3,000 frames).
    """

    episodes: int = 50
    workers: int = 16
    mode: str = "sync"
    runs: int = 1
    seed: int = 0
    map_name: str = "small"
    max_episode_steps: int = 1000
    threads: int = 0
    device: str = "cpu"
    learning_rate: float | None = None
    oi_learning_rate: float | None = None
    ac_learning_rate: float | None = None

    def __post_init__(self) -> None:
        """Validate every setting, and the size, before any training (the first run's configs
        are built here: what they refuse is refused now, not after the first agent trained)."""
        plain_fields(self)
        check_integer("runs", self.runs, 1)
        check_integer("episodes", self.episodes, 1)
        check_integer("max_episode_steps", self.max_episode_steps, 1)
        check_integer("workers", self.workers, 1)
        check_integer("seed", self.seed, 0, MAX_SEED - self.runs + 1)
        frames = 2 * self.runs * self.workers * self.episodes * self.max_episode_steps
        check_frames(frames, f"--runs {self.runs} x 2 agents x --workers {self.workers} x "
                     f"--episodes {self.episodes} x --max-episode-steps {self.max_episode_steps}",
                     "lower --runs, --episodes or --max-episode-steps")
        run = fig6_run(self, 0)
        for name in ("oi", "ac"):
            check_segment(fig6_agent(name, self), run)


def fig6_run(config: Fig6Config, r: int) -> RunConfig:
    """The run config of run ``r`` (both agents): ``config.episodes`` episodes per worker."""
    return RunConfig(
        map_name=config.map_name,
        max_episode_steps=config.max_episode_steps,
        workers=config.workers,
        mode=config.mode,
        total_frames=0,
        episodes_per_worker=config.episodes,
        seed=config.seed + r,
        device=config.device,
        threads=config.threads,
    )


def fig6_agent(name: str, config: Fig6Config) -> Any:
    """The config of agent ``name`` in the experiment: the defaults (tuned for A2C) and the given
    learning rate (the agent's own if given, else the shared one); the runner makes them
    per-worker in async mode (:func:`oi.agents.deep.config.effective_optimizer`)."""
    own = {"oi": config.oi_learning_rate, "ac": config.ac_learning_rate}.get(name)
    rate = own if own is not None else config.learning_rate
    fields = {} if rate is None else {"learning_rate": rate}
    return agent_config(name, **fields)


def episode_curve(rows: list[dict[str, float]], workers: int, episodes: int) -> np.ndarray:
    """``float[episodes]``: mean over workers of the length of each worker's k-th episode.

    Raises:
        ValueError: a worker has fewer than ``episodes`` episodes.
    """
    lengths = np.full((workers, episodes), np.nan)
    for row in rows:
        w, k = int(row["worker"]), int(row["episode"]) - 1
        if w < workers and 0 <= k < episodes:
            lengths[w, k] = row["length"]
    if np.isnan(lengths).any():
        missing = sorted({int(w) for w in np.argwhere(np.isnan(lengths))[:, 0]})
        raise ValueError(f"workers {missing} have fewer than {episodes} episodes")
    return lengths.mean(axis=0)


def largest_gap(oi_curve: np.ndarray, ac_curve: np.ndarray) -> dict[str, float | int]:
    """Where ``AC − OI`` is largest in absolute value; the episode is 1-based as in the paper."""
    gap = ac_curve - oi_curve
    k = int(np.argmax(np.abs(gap)))
    return {"steps": float(gap[k]), "episode": k + 1}


def write_results(out: Path, curves: dict[str, np.ndarray], meta: dict[str, Any]) -> dict[str, Any]:
    """``curves.csv``, ``fig6.json`` and ``fig6.png`` in ``out``; returns the JSON content.

    Args:
        out: The output folder.
        curves: Per agent (``"oi"``, ``"ac"``), ``float[episodes]`` (one run) or
            ``float[runs, episodes]``: each run's curve.
        meta: Recorded beside the curves.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stacks = {name: np.atleast_2d(np.asarray(c, dtype=float)) for name, c in curves.items()}
    bands = {name: mean_band(stack, student=True) for name, stack in stacks.items()}
    oi_curve, ac_curve = bands["oi"][0], bands["ac"][0]
    gap_low, gap_high = gap_interval(stacks["oi"], stacks["ac"])
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["episode", "oi", "oi_low", "oi_high", "ac", "ac_low", "ac_high", "gap",
                     "gap_low", "gap_high"])
    for k in range(len(oi_curve)):
        writer.writerow([k + 1, *(f"{x:.3f}" for x in (
            bands["oi"][0][k], bands["oi"][1][k], bands["oi"][2][k],
            bands["ac"][0][k], bands["ac"][1][k], bands["ac"][2][k],
            ac_curve[k] - oi_curve[k], gap_low[k], gap_high[k]))])
    write_text(out / "curves.csv", buffer.getvalue())
    gap = largest_gap(oi_curve, ac_curve)
    k = int(gap["episode"]) - 1
    summary = {
        "largest_gap": {**gap, "ci": [float(gap_low[k]), float(gap_high[k])]},
        "paper": PAPER_LARGEST_GAP,
        "curves": {"oi": oi_curve.tolist(), "ac": ac_curve.tolist()},
        "bands": {name: {"low": band[1].tolist(), "high": band[2].tolist()}
                  for name, band in bands.items()},
        "run_curves": {name: stack.tolist() for name, stack in stacks.items()},
        **meta,
    }
    write_json(out / "fig6.json", summary)
    fig, ax = plt.subplots(figsize=(6, 4))
    x = np.arange(1, len(oi_curve) + 1)
    for name, label in (("oi", "Option-Interruption"), ("ac", "Actor-Critic")):
        mean, low, high = bands[name]
        (line,) = ax.plot(x, mean, label=label)
        if stacks[name].shape[0] > 1:
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, lw=0)
    ax.axvline(gap["episode"], color="grey", lw=0.8, ls="--")
    ax.set_xlabel("episode")
    runs = max(stack.shape[0] for stack in stacks.values())
    over = f"{meta['workers']} workers" + (f", mean and 95% CI over {runs} runs" if runs > 1 else "")
    ax.set_ylabel(f"average episode length ({over})", fontsize=8)
    mode = {"sync": "A2C", "async": "A3C"}.get(str(meta.get("mode")), str(meta.get("mode")))
    ax.set_title(f"map {meta.get('map')}, {mode}: largest gap {gap['steps']:.0f} steps at episode "
                 f"{gap['episode']}", fontsize=10)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, out / "fig6.png", dpi=120)
    plt.close(fig)
    return summary


def _learner_threads(path: Path) -> int | None:
    """The torch threads a sync run's learner used (its ``runtime.json``; None in async mode)."""
    try:
        return int(json.loads((path / "runtime.json").read_text())["threads"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _earlier_run(runs_dir: Path, agent: Any, run: RunConfig) -> Path | None:
    """The run folder under ``runs_dir`` of this agent and run config with a checkpoint (the
    newest if several), or None: what an interrupted experiment continues."""
    from oi.agents.deep.config import agent_config_from_dict, run_config_from_dict

    found = []
    for config_file in sorted(runs_dir.glob("*/config.json")):
        folder = config_file.parent
        try:
            saved = json.loads(config_file.read_text())
            same = (agent_config_from_dict(saved["agent"]) == agent
                    and run_config_from_dict(saved["run"]) == run)
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if same and (folder / "checkpoint.pt").is_file():
            found.append(folder)
    return found[-1] if found else None


def _train_or_continue(agent: Any, run: RunConfig, runs_dir: Path, episodes: int, *,
                       show_progress: bool) -> Path:
    """The folder of a finished run of ``agent`` under ``run``: an earlier one (continued from
    its checkpoint if it stopped short of ``episodes`` per worker), else a new one."""
    from oi.runners.train import resume, train

    folder = _earlier_run(runs_dir, agent, run) if runs_dir.is_dir() else None
    if folder is not None:
        try:
            episode_curve(read_episodes(folder / "episodes.csv"), run.workers, episodes)
            return folder
        except (OSError, ValueError):
            resume(folder, show_progress=show_progress)
            return folder
    created, _ = train(agent, run, runs_dir, show_progress=show_progress)
    return Path(created.path)


def reproduce_fig6(config: Fig6Config, out: str | Path, *, show_progress: bool = True) -> dict[str, Any]:
    """Train both agents and write the figure, its curves and its largest gap into ``out``.

    Started again on the same ``out`` with the same config, finished runs are read back and an
    interrupted one continues from its checkpoint.
    """
    out = Path(out)
    curves: dict[str, list[np.ndarray]] = {"oi": [], "ac": []}
    runs: dict[str, list[str]] = {"oi": [], "ac": []}
    threads: dict[str, list[int | None]] = {"oi": [], "ac": []}
    for r in range(config.runs):
        for name in ("oi", "ac"):
            run = fig6_run(config, r)
            agent = fig6_agent(name, config)
            folder = _train_or_continue(agent, run, out / "runs", config.episodes,
                                        show_progress=show_progress)
            rows = read_episodes(folder / "episodes.csv")
            curves[name].append(episode_curve(rows, config.workers, config.episodes))
            runs[name].append(str(folder))
            threads[name].append(_learner_threads(folder))
    stacks = {name: np.stack(c) for name, c in curves.items()}
    meta = {
        "workers": config.workers,
        "episodes": config.episodes,
        "mode": config.mode,
        "runs": runs,
        "seed": config.seed,
        "map": config.map_name,
        "max_episode_steps": config.max_episode_steps,
        "learning_rate": {name: fig6_agent(name, config).learning_rate for name in ("oi", "ac")},
        # a sync run repeats only at the same thread count: the setting, and what each run used
        "threads": {"setting": config.threads, **threads},
    }
    if config.mode == "async":
        per_agent = {name: effective_optimizer(fig6_agent(name, config), run) for name in ("oi", "ac")}
        meta["learning_rate_per_worker"] = {name: e.learning_rate for name, e in per_agent.items()}
        meta["adam_betas"] = [per_agent["oi"].adam_beta1, per_agent["oi"].adam_beta2]
    return write_results(out, stacks, meta)
