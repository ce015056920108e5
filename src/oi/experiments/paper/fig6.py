"""Fig. 6 of the paper: average episode length per episode, Option-Interruption versus AC.

Both agents train on one map with the same workers and seed; the curve of an agent is, for each
episode index ``k``, the length of every worker's ``k``-th episode averaged over the workers (and
over ``runs`` independent seeds). The paper reports the largest distance between the curves:
143 steps at the 14th episode.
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
    learning rate; the runner makes them per-worker in async mode
    (:func:`oi.agents.deep.config.effective_optimizer`)."""
    fields = {} if config.learning_rate is None else {"learning_rate": config.learning_rate}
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
    """``curves.csv``, ``fig6.json`` and ``fig6.png`` in ``out``; returns the JSON content."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    oi_curve, ac_curve = curves["oi"], curves["ac"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["episode", "oi", "ac", "gap"])
    for k, (a, b) in enumerate(zip(oi_curve, ac_curve, strict=True)):
        writer.writerow([k + 1, f"{a:.3f}", f"{b:.3f}", f"{b - a:.3f}"])
    write_text(out / "curves.csv", buffer.getvalue())
    summary = {
        "largest_gap": largest_gap(oi_curve, ac_curve),
        "paper": PAPER_LARGEST_GAP,
        "curves": {"oi": oi_curve.tolist(), "ac": ac_curve.tolist()},
        **meta,
    }
    write_json(out / "fig6.json", summary)
    fig, ax = plt.subplots(figsize=(6, 4))
    x = np.arange(1, len(oi_curve) + 1)
    ax.plot(x, oi_curve, label="Option-Interruption")
    ax.plot(x, ac_curve, label="Actor-Critic")
    gap = summary["largest_gap"]
    ax.axvline(gap["episode"], color="grey", lw=0.8, ls="--")
    ax.set_xlabel("episode")
    ax.set_ylabel(f"average episode length (over {meta['workers']} workers)")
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


def reproduce_fig6(config: Fig6Config, out: str | Path, *, show_progress: bool = True) -> dict[str, Any]:
    """Train both agents and write the figure, its curves and its largest gap into ``out``."""
    from oi.runners.train import train

    out = Path(out)
    curves: dict[str, list[np.ndarray]] = {"oi": [], "ac": []}
    runs: dict[str, list[str]] = {"oi": [], "ac": []}
    threads: dict[str, list[int | None]] = {"oi": [], "ac": []}
    for r in range(config.runs):
        for name in ("oi", "ac"):
            run = fig6_run(config, r)
            agent = fig6_agent(name, config)
            folder, _ = train(agent, run, out / "runs", show_progress=show_progress)
            rows = read_episodes(folder.episodes_csv)
            curves[name].append(episode_curve(rows, config.workers, config.episodes))
            runs[name].append(str(folder.path))
            threads[name].append(_learner_threads(folder.path))
    mean = {name: np.mean(np.stack(c), axis=0) for name, c in curves.items()}
    meta = {
        "workers": config.workers,
        "episodes": config.episodes,
        "mode": config.mode,
        "runs": runs,
        "seed": config.seed,
        "map": config.map_name,
        "max_episode_steps": config.max_episode_steps,
        "learning_rate": fig6_agent("oi", config).learning_rate,
        # a sync run repeats only at the same thread count: the setting, and what each run used
        "threads": {"setting": config.threads, **threads},
    }
    if config.mode == "async":
        effective = effective_optimizer(fig6_agent("oi", config), run)
        meta["learning_rate_per_worker"] = effective.learning_rate
        meta["adam_betas"] = [effective.adam_beta1, effective.adam_beta2]
    return write_results(out, mean, meta)
