"""Which observation channels help a learned explorer (``oi reproduce observations``).

The exploration environment can show the paper's 80x80 egocentric patch alone
(``observation="paper"``) or with extra channels: ``global`` (the whole known map shrunk to 80x80,
the robot marked) and ``trail`` (where the robot has been, in the patch's window); see
:mod:`oi.envs.exploration.observation`. This experiment trains deep Option-Interruption over the
paper's move options in Fig. 6's setting (one map, A2C, 16 environments, a number of episodes per
environment) once per observation and seed, and measures

* training: the mean episode length over episodes ``1-5``, ``6-20`` and ``21-`` (the mean over the
  environments of each one's k-th episode, as Fig. 6 plots it, then over seeds);
* deployment: the trained policy from ``eval_starts`` starts per seed, sampled and greedy (the
  deep agent's default rule, ``loop_free``): successes (the coverage threshold within the step
  cap) and the mean steps of the successful episodes;

beside the gain / distance frontier explorer from the same starts. A run keeps its run folders in
``OUT/runs`` and goes on from them when started again.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from oi.errors import ConfigError
from oi.utils.atomic import write_json, write_text
from oi.utils.numbers import MAX_SEED, check_integer, plain_fields

#: The observations compared: the paper's patch, with the trail, with the global map, with both.
OBSERVATIONS: tuple[str, ...] = ("paper", "paper+trail", "paper+global", "paper+global+trail")
#: First reset seed of the deployment episodes (disjoint from the training environments' seeds).
EVAL_SEED = 7000


@dataclass(frozen=True)
class ObservationSettings:
    """The size of the experiment.

    Attributes:
        observations: The ``observation`` settings compared.
        seeds: Training seeds per observation (``seed``, ``seed + 1``, ...).
        episodes: Episodes per environment (the stop rule, as in Fig. 6).
        workers: A2C environments.
        map_name: The map (Fig. 6's default: ``small``, the studio).
        max_episode_steps: Step cap of training and deployment episodes.
        eval_starts: Deployment starts per seed (reset seeds ``EVAL_SEED ..``).
        seed: The first training seed.
    """

    observations: tuple[str, ...] = OBSERVATIONS
    seeds: int = 2
    episodes: int = 50
    workers: int = 16
    map_name: str = "small"
    max_episode_steps: int = 1000
    eval_starts: int = 10
    seed: int = 0

    def __post_init__(self) -> None:
        plain_fields(self)
        for name in ("seeds", "episodes", "workers", "max_episode_steps", "eval_starts"):
            check_integer(name, getattr(self, name), 1)
        if not isinstance(self.observations, tuple) or not all(
                isinstance(o, str) for o in self.observations):
            raise ConfigError(f"observations must be a tuple of observation settings, got "
                              f"{self.observations!r}")
        if not self.observations or len(set(self.observations)) != len(self.observations):
            raise ConfigError(f"observations must be distinct and not empty, got {self.observations!r}")
        from oi.envs.exploration.observation import parse_observation
        from oi.experiments.budget import check_exploration_steps, check_frames

        for name in self.observations:
            parse_observation(name)
        n = len(self.observations)
        check_integer("seed", self.seed, 0, MAX_SEED - self.seeds + 1)
        check_frames(n * self.seeds * self.workers * self.episodes * self.max_episode_steps,
                     f"{n} observations x --seeds {self.seeds} x {self.workers} workers x "
                     f"--episodes {self.episodes} x a step cap of {self.max_episode_steps}",
                     "lower --seeds or --episodes")
        check_exploration_steps(n * self.seeds * self.eval_starts * 3 * self.max_episode_steps,
                                f"{n} observations x --seeds {self.seeds} x --eval-starts "
                                f"{self.eval_starts} x 3 policies x a step cap of "
                                f"{self.max_episode_steps}", "lower --eval-starts")


#: Named sizes: ``small`` runs in about a minute, ``default`` in about 20 minutes on 2 cores.
SIZES: dict[str, ObservationSettings] = {
    "small": ObservationSettings(seeds=1, episodes=4, workers=4, max_episode_steps=300, eval_starts=2),
    "default": ObservationSettings(),
}


def _run_config(settings: ObservationSettings, observation: str, seed: int) -> Any:
    from oi.agents.deep.config import RunConfig

    return RunConfig(map_name=settings.map_name, env_kwargs={"observation": observation},
                     max_episode_steps=settings.max_episode_steps, workers=settings.workers,
                     mode="sync", total_frames=0, episodes_per_worker=settings.episodes, seed=seed,
                     threads=1)


def train_one(settings: ObservationSettings, observation: str, seed: int, out: Path,
              show_progress: bool = True) -> Path:
    """Train (or finish training) Option-Interruption with one observation and seed; returns the
    run folder (recorded in ``OUT/runs/OBSERVATION__SEED.json`` so that a rerun finds it)."""
    from oi.agents.deep.config import agent_config
    from oi.runners.checkpoint import load_checkpoint
    from oi.runners.train import resume, train

    marker = out / "runs" / f"{observation}__{seed}.json"
    if marker.is_file():
        folder = Path(json.loads(marker.read_text())["folder"])
        checkpoint = folder / "checkpoint.pt"
        if checkpoint.is_file():
            if min(load_checkpoint(checkpoint)["counters"]["episodes"]) < settings.episodes:
                resume(folder, show_progress=show_progress)
            return folder
    created, _ = train(agent_config("oi"), _run_config(settings, observation, seed), out / "runs",
                       show_progress=show_progress, tensorboard=False)
    write_json(marker, {"folder": str(created.path), "observation": observation, "seed": seed})
    return Path(created.path)


def _deployed(folder: Path, settings: ObservationSettings) -> dict[str, dict[str, Any]]:
    from oi.experiments.evaluate import load_policy, policy_episode

    model, agent, run = load_policy(folder)
    result = {}
    for mode, greedy in (("sampled", False), ("greedy", True)):
        episodes = [policy_episode(model, agent, run, EVAL_SEED + k, greedy=greedy)
                    for k in range(settings.eval_starts)]
        result[mode] = {"success": sum(e["success"] for e in episodes),
                        "steps": [e["steps"] for e in episodes if e["success"]]}
    return result


def _frontier(settings: ObservationSettings) -> dict[str, Any]:
    import gymnasium as gym

    import oi  # noqa: F401  (registers the environments)
    from oi.experiments.evaluate import frontier_episode

    env = gym.make("oi/Exploration-v0", map_name=settings.map_name,
                   max_steps=settings.max_episode_steps).unwrapped
    episodes = [frontier_episode(env, EVAL_SEED + k) for k in range(settings.eval_starts)]
    return {"success": sum(e["success"] for e in episodes),
            "steps": [e["steps"] for e in episodes if e["success"]]}


def _curve_means(curve: np.ndarray) -> dict[str, float | None]:
    bands = {"1-5": curve[:5], "6-20": curve[5:20], "21-": curve[20:]}
    return {name: (float(band.mean()) if band.size else None) for name, band in bands.items()}


def reproduce_observations(settings: ObservationSettings, out: str | Path, *,
                           show_progress: bool = True) -> dict[str, Any]:
    """Train and deploy every observation and seed; write ``observations.json`` and
    ``observations.md`` into ``out``; returns the document."""
    import torch

    from oi.experiments.paper.fig6 import episode_curve
    from oi.runners.metrics import read_episodes

    out = Path(out)
    rows: dict[str, Any] = {}
    for observation in settings.observations:
        curves, deployed = [], []
        for k in range(settings.seeds):
            seed = settings.seed + k
            folder = train_one(settings, observation, seed, out, show_progress)
            torch.set_num_threads(1)
            curves.append(episode_curve(read_episodes(folder / "episodes.csv"), settings.workers,
                                        settings.episodes))
            deployed.append(_deployed(folder, settings))
        curve = np.mean(curves, axis=0)
        row: dict[str, Any] = {"training": _curve_means(curve), "curve": curve.tolist()}
        for mode in ("sampled", "greedy"):
            steps = [s for d in deployed for s in d[mode]["steps"]]
            row[mode] = {"success": sum(d[mode]["success"] for d in deployed),
                         "episodes": settings.eval_starts * settings.seeds,
                         "mean_steps": float(np.mean(steps)) if steps else None,
                         "per_seed": [d[mode] for d in deployed]}
        rows[observation] = row
    frontier = _frontier(settings)
    document = {"settings": dataclasses.asdict(settings), "observations": rows,
                "frontier": {"success": frontier["success"], "episodes": settings.eval_starts,
                             "mean_steps": float(np.mean(frontier["steps"])) if frontier["steps"] else None}}
    write_json(out / "observations.json", document)
    write_text(out / "observations.md", format_table(document))
    return document


def format_table(document: dict[str, Any]) -> str:
    """The results as a Markdown table."""
    def num(x: float | None) -> str:
        return "-" if x is None else f"{x:.1f}"

    def deployed(d: dict[str, Any]) -> str:
        return f"{d['success']}/{d['episodes']}, {num(d['mean_steps'])}"

    lines = ["| observation | episodes 1-5 | 6-20 | 21- | sampled: success, steps | "
             "greedy (loop-free): success, steps |", "|---|---|---|---|---|---|"]
    for name, row in document["observations"].items():
        t = row["training"]
        lines.append(f"| `{name}` | {num(t['1-5'])} | {num(t['6-20'])} | {num(t['21-'])} | "
                     f"{deployed(row['sampled'])} | {deployed(row['greedy'])} |")
    f = document["frontier"]
    lines.append(f"| gain / distance frontier explorer (same starts) | | | | {deployed(f)} | |")
    return "\n".join(lines) + "\n"
