"""Learning from the teacher, then from reward: each stage of the learned explorer, as deployed.

The stages, all over the same options (``targets-K`` and the four moves) and the same network
(scored heads), trained on generated training houses and evaluated on the evaluation houses
(seeds disjoint from training) or a folder of maps, from several starts each, greedily (the
agent's own greedy rule) and sampled:

* **imitation, iteration i**: behaviour cloning of the teacher (i = 0), then DAgger on the
  learner's own states (i = 1 .. n; :mod:`oi.runners.imitation`);
* **imitation, no interruption**: the last imitation network with its terminations off (the
  same meta-policy; every option runs to its natural end): what the learned interruptions add;
* **imitation + Eq. 6/7**: Option-Interruption A2C (Eq. 6 and Eq. 7 unchanged) started from the
  imitation weights (``RunConfig.init``), on a new generated house per episode;
* **imitation + Eq. 6/7, no interruption**: the same fine-tuning with interruption off;
* **Eq. 6/7 alone** (when asked, ``pure_frames``): the same A2C from the paper's initialisation.

Beside them, on the same maps and starts: the strongest classic explorer measured
(``frontier-gain-nodes``, ``oi bench explorers``), against which every stage's path is paired,
the cluster rule ``frontier-gain`` (the rule the ``targets-K`` options rank by and the teacher
continues with), and the teacher acting on its own answers
(:class:`oi.explorers.teacher.TeacherExplorer`, on the first ``teacher_maps`` maps: it simulates
whole episodes at every decision). The table gives success, path and steps to 95% coverage with
bootstrap intervals, collisions, the paired difference with the reference, the share of the
teacher's own reduction each stage keeps (on the teacher's episodes) and the wall time per
episode against the reference's. With ``large_maps``, the same rows (the teacher left out) also
run on the first large houses (:func:`oi.experiments.studies.explorers.write_large_houses`), a table of
their own.

Started again on the same output folder it goes on from its files (the imitation run folder,
the fine-tuning run folders, one JSON per stage and map of evaluation episodes).
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from oi.agents.deep.imitation import ImitationLoss
from oi.errors import ConfigError
from oi.experiments.studies.explorer import evaluate_cached
from oi.runners.imitation import ImitationConfig
from oi.utils.atomic import write_json, write_text

#: The classic explorer every row is paired with: the strongest measured (``oi bench explorers``).
REFERENCE = "frontier-gain-nodes"
#: The table's label of the reference.
CLASSIC_LABEL = "frontier-gain-nodes (strongest classic, reference)"
#: The cluster rule: the rule the ``targets-K`` options rank by, and the teacher's continuation.
CLUSTER = "frontier-gain"
#: The table's label of the cluster rule (with the ranking ``clusters``: the options' ranking rule;
#: with ``nodes`` the options rank by the reference itself).
CLUSTER_LABEL = "frontier-gain (clusters: the options' ranking rule)"
#: The cluster rule's label when the options rank by the reference (``ranking="nodes"``).
CLUSTER_LABEL_NODES = "frontier-gain (clusters)"
#: The table's label of the teacher.
TEACHER_LABEL = "teacher (simulates its starts, reference)"
#: Suffix of the sampled rows.
SAMPLED = ", sampled"


@dataclass(frozen=True)
class ImitationExperiment:
    """The size and settings of the experiment (every field is recorded in its results).

    Attributes:
        imitation: The imitation run (:class:`oi.runners.imitation.ImitationConfig`).
        fine_tune_frames: Frames of each Eq. 6/7 fine-tuning run (0: no fine-tuning).
        fine_tune_workers: Environments of the A2C fine-tuning.
        fine_tune_fields: Settings of the fine-tuning agent (its learning rate, entropy weight;
            ``gamma`` for another discount than the imitation's).
        fine_tune_reward: The fine-tuning's reward (a key of
            :data:`oi.runners.imitation.REWARDS`; empty: the imitation run's, Eq. 8 by default).
        pure_frames: Frames of Eq. 6/7 alone over the same options (0: not run).
        eval_maps: Evaluation houses (or the first files of ``maps_dir``).
        eval_starts: Starts per map (reset seeds ``0 .. eval_starts - 1``).
        teacher_maps: Maps (the first ones) on which the teacher runs.
        teacher_mid_route_rate: The teacher's share of states along a route where it considers
            interrupting (as in its labelled episodes).
        sampled: Also deploy every learned stage with its sampled behaviour.
        iterations: Evaluate every DAgger iteration (else the last only).
        maps_dir: Evaluate on this folder of map files instead of the evaluation set.
        large_maps: Also evaluate every row but the teacher on this many large houses
            (``eval_starts`` starts each; 0: none).
    """

    imitation: ImitationConfig = field(default_factory=ImitationConfig)
    fine_tune_frames: int = 0
    fine_tune_workers: int = 16
    fine_tune_fields: dict[str, Any] = field(default_factory=lambda: {"learning_rate": 5e-5,
                                                                        "entropy_coef": 0.01})
    fine_tune_reward: str = ""
    pure_frames: int = 0
    eval_maps: int = 20
    eval_starts: int = 5
    teacher_maps: int = 4
    teacher_mid_route_rate: float = 0.25
    sampled: bool = True
    iterations: bool = True
    maps_dir: str | None = None
    large_maps: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.imitation, dict):
            object.__setattr__(self, "imitation", ImitationConfig(**self.imitation))
        for name, low in (("fine_tune_frames", 0), ("fine_tune_workers", 1), ("pure_frames", 0),
                          ("eval_maps", 1), ("eval_starts", 1), ("teacher_maps", 0),
                          ("large_maps", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ConfigError(f"{name} must be an integer >= {low}, got {value!r}")
        from oi.runners.imitation import REWARDS

        if self.fine_tune_reward and self.fine_tune_reward not in REWARDS:
            raise ConfigError(f"fine_tune_reward must be one of {sorted(REWARDS)} (or empty), got "
                              f"{self.fine_tune_reward!r}")
        if not isinstance(self.fine_tune_fields, dict):
            raise ConfigError(f"fine_tune_fields must be a dict of agent settings, got "
                              f"{self.fine_tune_fields!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain types."""
        return dataclasses.asdict(self)


#: Named sizes: ``small`` runs in minutes (a smoke test of every stage), ``default`` is the
#: measurement, sized from the costs measured on 2 shared cores (docs/explorer.md): the teacher
#: labels about 99 decisions per training house at 0.77 s each (16 houses: 20 min), DAgger about
#: 113 of the learner's decisions per house at 0.24 s (8 houses: 4 min), fitting costs 3 ms per
#: state and epoch (4 min), A2C fine-tuning runs at 145-320 frames/s (3 x 60,000 frames: 9-21
#: min), evaluation 12 learned rows x 60 episodes at 1.1-2 s, the classics, and the teacher on 8
#: houses x 3 starts at 5-13 s (15-27 min): about 55 minutes on a quiet machine, 90 under a load
#: of 4.
SIZES: dict[str, ImitationExperiment] = {
    "small": ImitationExperiment(ImitationConfig(houses=1, teacher_houses=1, dagger_iterations=1, epochs=2,
                                                 max_steps=300),
                                 fine_tune_frames=800, fine_tune_workers=4, eval_maps=2, eval_starts=1,
                                 teacher_maps=1, sampled=False),
    "default": ImitationExperiment(ImitationConfig(houses=8, teacher_houses=16, dagger_iterations=1,
                                                   epochs=20, loss=ImitationLoss(value_coef=0.1)),
                                   fine_tune_frames=60_000, pure_frames=60_000, eval_starts=3,
                                   teacher_maps=8),
}


# --------------------------------------------------------------------------- training
def fine_tune(imitation_dir: str | Path, experiment: ImitationExperiment, out: str | Path, *,
              interruption: bool = True, frames: int | None = None, from_scratch: bool = False,
              show_progress: bool = True) -> Path:
    """Option-Interruption A2C (Eq. 6 and 7) over the imitation run's options, on a new generated
    house per episode, started from the imitation weights (``from_scratch``: from the paper's
    initialisation instead); finished or resumed where it stopped. Returns its run folder.

    Args:
        imitation_dir: The imitation run folder (its ``checkpoint.pt`` is the start).
        experiment: Sizes and the fine-tuning agent's settings.
        out: Parent folder of the run folder (a marker file there remembers it).
        interruption: Learn terminations (Eq. 7) and interrupt; False: No-Interruption.
        frames: Frames of the run (default ``experiment.fine_tune_frames``).
        from_scratch: Do not start from the imitation weights.
        show_progress: Draw the progress bar.
    """
    from oi.runners.checkpoint import load_checkpoint
    from oi.runners.train import resume, train

    config = experiment.imitation
    if experiment.fine_tune_reward:
        config = dataclasses.replace(config, reward=experiment.fine_tune_reward)
    frames = experiment.fine_tune_frames if frames is None else frames
    name = ("eq67" if from_scratch else "fine-tune") + ("" if interruption else "-no-interruption")
    name += f"-{config.reward}-gamma-{experiment.fine_tune_fields.get('gamma', config.gamma)}"
    marker = Path(out) / f"{name}.json"
    if marker.is_file():
        folder = Path(json.loads(marker.read_text())["folder"])
        if (folder / "checkpoint.pt").is_file():
            state = load_checkpoint(folder / "checkpoint.pt")
            if state["counters"]["frames"] < frames:
                resume(folder, show_progress=show_progress)
            return folder
    agent = dataclasses.replace(config.agent_config(), interruption=interruption,
                                **experiment.fine_tune_fields)
    run = config.run_config(workers=experiment.fine_tune_workers, total_frames=frames,
                            init="" if from_scratch else str(Path(imitation_dir).resolve()))
    created, _ = train(agent, run, Path(out), show_progress=show_progress)
    write_json(marker, {"folder": str(created.path.resolve()), "stage": name})
    return Path(created.path)


def load_network(path: str | Path) -> tuple[Any, Any, Any]:
    """The network of a checkpoint file (or run folder), its agent and run configs."""
    from oi.agents.deep.config import agent_config_from_dict, run_config_from_dict
    from oi.agents.deep.network import build_network
    from oi.errors import CheckpointError
    from oi.runners.checkpoint import checkpoint_config, load_checkpoint
    from oi.runners.envs import network_spec

    state = load_checkpoint(path)
    document = checkpoint_config(state)
    try:
        agent = agent_config_from_dict(document["agent"])
        run = run_config_from_dict(document["run"])
    except (KeyError, TypeError, ConfigError) as err:
        raise CheckpointError(f"checkpoint {str(path)!r} holds no usable config: {err}") from err
    spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
    model = build_network(agent, *spec)
    model.load_state_dict(state["model"])
    model.eval()
    return model, agent, run


# --------------------------------------------------------------------------- evaluation
def _timed(episode: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    began = time.perf_counter()
    row = episode()
    row["seconds"] = time.perf_counter() - began
    return row


def _learned_row(model: Any, agent: Any, run: Any, greedy: bool, map_name: str, start: int) -> dict[str, Any]:
    from oi.experiments.studies.explorer import learned_episode

    return _timed(lambda: learned_episode(model, agent, run, map_name, start, greedy=greedy))


def _explorer_row(name: str, factory: Callable[[Any, int], Any] | None, map_name: str, start: int
                  ) -> dict[str, Any]:
    from oi.experiments.studies.explorer import classic_episode

    return _timed(lambda: classic_episode(name, map_name, start, factory))


def _teacher_factory(experiment: ImitationExperiment) -> Callable[[Any, int], Any]:
    from oi.explorers.teacher import TeacherExplorer

    config = experiment.imitation

    def make(env: Any, start: int) -> Any:
        return TeacherExplorer(env, config.teacher(), margin=config.loss.switch_margin,
                               mid_route_rate=experiment.teacher_mid_route_rate, seed=start)

    return make


def stage_summary(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """:func:`oi.experiments.studies.explorer.summarise` against the best classic explorer, with, per
    policy, the share of the teacher's reduction it keeps on the teacher's episodes and its wall
    time per episode against the classic's."""
    from oi.experiments.studies.explorer import summarise

    summary = summarise(rows, CLASSIC_LABEL)
    by: dict[str, dict[tuple[str, int], dict[str, Any]]] = {}
    for row in rows:
        by.setdefault(row["policy"], {})[(row["map"], row["start"])] = row
    classic, teacher = by.get(CLASSIC_LABEL, {}), by.get(TEACHER_LABEL, {})
    shared = [key for key, r in teacher.items() if r["success"] and classic.get(key, {}).get("success")]
    teacher_gain = (np.mean([1 - teacher[key]["path_to_95"] / classic[key]["path_to_95"] for key in shared])
                    if shared else None)
    classic_seconds = np.mean([r["seconds"] for r in classic.values()]) if classic else None
    for name, mine in by.items():
        keys = [key for key in shared if key in mine and mine[key]["success"]]
        gain = (np.mean([1 - mine[key]["path_to_95"] / classic[key]["path_to_95"] for key in keys])
                if keys else None)
        summary[name]["teacher_episodes"] = len(keys)
        summary[name]["shorter_on_teacher_episodes"] = None if gain is None else float(gain)
        kept = float(gain / teacher_gain) if gain is not None and teacher_gain else None
        summary[name]["teacher_reduction_kept"] = kept
        seconds = float(np.mean([r["seconds"] for r in mine.values()]))
        summary[name]["seconds_per_episode"] = seconds
        summary[name]["time_vs_classic"] = float(seconds / classic_seconds) if classic_seconds else None
    return summary


#: The table's order of rows, by the start of their labels (a sampled row after its greedy one).
ROW_ORDER = (CLASSIC_LABEL, CLUSTER_LABEL, CLUSTER_LABEL_NODES, TEACHER_LABEL,
             "imitation (behaviour cloning)", "imitation (DAgger", "imitation, no interruption",
             "imitation + Eq. 6/7 (OI)",
             "imitation + Eq. 6/7, no interruption", "Eq. 6/7 alone")


def _row_order(name: str) -> tuple[int, str, bool]:
    rank = next((i for i, start in enumerate(ROW_ORDER) if name.startswith(start)), len(ROW_ORDER))
    sampled = name.endswith(SAMPLED)
    return rank, name.removesuffix(SAMPLED), sampled


def format_stage_table(summary: dict[str, dict[str, Any]]) -> str:
    """The summary as a Markdown table."""
    def pct(x: Any) -> str:
        return "-" if x is None else f"{100 * x:+.1f}%"

    lines = ["| policy | episodes | success | path to 95% (m) | collisions | shorter than "
             f"{REFERENCE} (paired, 95% CI) | on the teacher's episodes | of the teacher's reduction | "
             f"s per episode (x {REFERENCE}) |", "|---|---|---|---|---|---|---|---|---|"]
    for name, s in sorted(summary.items(), key=lambda item: _row_order(item[0])):
        path = "-" if s["path_to_95_m"] is None else (
            f"{s['path_to_95_m']:.1f} [{s['path_to_95_ci'][0]:.1f}, {s['path_to_95_ci'][1]:.1f}]")
        ci = s["shorter_than_best_classic_ci"]
        paired = pct(s["shorter_than_best_classic"]) + (
            f" [{100 * ci[0]:+.1f}, {100 * ci[1]:+.1f}]" if ci and np.isfinite(ci[0]) else "")
        kept = "-" if s["teacher_reduction_kept"] is None else f"{100 * s['teacher_reduction_kept']:.0f}%"
        ratio = "" if s["time_vs_classic"] is None else f" ({s['time_vs_classic']:.1f}x)"
        on_teacher = f"{pct(s['shorter_on_teacher_episodes'])} (n={s['teacher_episodes']})"
        lines.append(f"| {name} | {s['episodes']} | {s['success_rate']:.0%} | {path} | "
                     f"{s['collisions']:.1f} | {paired} | {on_teacher} | {kept} | "
                     f"{s['seconds_per_episode']:.2f}{ratio} |")
    return "\n".join(lines) + "\n"


def _reward_note(experiment: ImitationExperiment) -> str:
    reward = experiment.fine_tune_reward or experiment.imitation.reward
    gamma = experiment.fine_tune_fields.get("gamma", experiment.imitation.gamma)
    return f" ({'Eq. 8' if reward == 'eq8' else reward} reward, γ {gamma})"


def _large_maps(out: Path, count: int) -> list[str]:
    """The first ``count`` large houses, written once into ``out/large-houses``."""
    from oi.envs.exploration.generator import large_house_seeds
    from oi.experiments.studies.explorers import write_large_houses

    folder = out / "large-houses"
    paths = [folder / f"large-{seed}.json" for seed in large_house_seeds(count)]
    if not all(p.is_file() for p in paths):
        paths = write_large_houses(folder, count)
    return [str(p) for p in paths]


def _stages(experiment: ImitationExperiment, imitation_dir: Path, out: Path, show_progress: bool
            ) -> list[tuple[str, Path, dict[str, Any]]]:
    """``(label, weights, agent changes)`` of every learned stage, training what is missing."""
    stages: list[tuple[str, Path, dict[str, Any]]] = []
    last = experiment.imitation.dagger_iterations
    chosen = range(last + 1) if experiment.iterations else [last]
    for i in chosen:
        what = "behaviour cloning" if i == 0 else f"DAgger iteration {i}"
        stages.append((f"imitation ({what})", imitation_dir / "weights" / f"iter-{i:02d}.pt", {}))
    stages.append(("imitation, no interruption", imitation_dir / "weights" / f"iter-{last:02d}.pt",
                   {"interruption": False}))
    runs = out / "runs"
    if experiment.fine_tune_frames:
        for interruption in (True, False):
            folder = fine_tune(imitation_dir, experiment, runs, interruption=interruption,
                               show_progress=show_progress)
            label = "imitation + Eq. 6/7" + (" (OI)" if interruption else ", no interruption (NI)")
            label += _reward_note(experiment)
            stages.append((label, folder / "checkpoint.pt", {}))
    if experiment.pure_frames:
        folder = fine_tune(imitation_dir, experiment, runs, frames=experiment.pure_frames, from_scratch=True,
                           show_progress=show_progress)
        label = "Eq. 6/7 alone (no imitation)" + _reward_note(experiment)
        stages.append((label, folder / "checkpoint.pt", {}))
    return stages


def _evaluate_set(experiment: ImitationExperiment, stages: list[tuple[str, Path, dict[str, Any]]],
                  maps: list[str], teacher_maps: list[str], out: Path, show_progress: bool
                  ) -> list[dict[str, Any]]:
    from tqdm import tqdm

    learned_rows = len(stages) * (2 if experiment.sampled else 1)
    total = experiment.eval_starts * (len(maps) * (learned_rows + 2) + len(teacher_maps))
    bar = tqdm(total=total, desc="evaluation episodes", unit="ep", disable=not show_progress)
    rows: list[dict[str, Any]] = []
    try:
        rows += evaluate_cached(CLASSIC_LABEL, maps, experiment.eval_starts,
                          partial(_explorer_row, REFERENCE, None), out, bar)
        cluster_label = CLUSTER_LABEL if experiment.imitation.ranking == "clusters" else CLUSTER_LABEL_NODES
        rows += evaluate_cached(cluster_label, maps, experiment.eval_starts,
                          partial(_explorer_row, CLUSTER, None), out, bar)
        if teacher_maps:
            rows += evaluate_cached(TEACHER_LABEL, teacher_maps, experiment.eval_starts,
                              partial(_explorer_row, "teacher", _teacher_factory(experiment)), out, bar)
        for label, weights, changes in stages:
            model, agent, run = load_network(weights)
            if changes:
                agent = dataclasses.replace(agent, **changes)
            rows += evaluate_cached(label, maps, experiment.eval_starts,
                              partial(_learned_row, model, agent, run, True), out, bar)
            if experiment.sampled:
                rows += evaluate_cached(label + SAMPLED, maps, experiment.eval_starts,
                                  partial(_learned_row, model, agent, run, False), out, bar)
    finally:
        bar.close()
    return rows


def reproduce_imitation(experiment: ImitationExperiment, out: str | Path, *, show_progress: bool = True,
                        log: Callable[[str], None] | None = None,
                        results: str | Path | None = None) -> dict[str, Any]:
    """Train every stage, evaluate them with the classic explorers and the teacher, write
    ``imitation_stages.json`` and ``imitation_stages.md`` into ``out`` (and the JSON to
    ``results`` too, when given); returns the summary (``{"evaluation": ..., "large": ...}``
    by map set, the large houses only with ``large_maps``)."""
    import torch

    from oi.experiments.studies.explorer import ExplorerSettings, maps_of
    from oi.runners.imitation import train_imitation

    began = time.perf_counter()
    out = Path(out)
    imitation_dir = out / "imitation"
    record = train_imitation(experiment.imitation, imitation_dir, show_progress=show_progress, log=log)
    stages = _stages(experiment, imitation_dir, out, show_progress)
    trained = time.perf_counter() - began
    torch.set_num_threads(1)
    maps = maps_of(ExplorerSettings(eval_maps=experiment.eval_maps, maps_dir=experiment.maps_dir))
    sets: dict[str, list[dict[str, Any]]] = {
        "evaluation": _evaluate_set(experiment, stages, maps, maps[: experiment.teacher_maps], out,
                                    show_progress)}
    if experiment.large_maps:
        large = _large_maps(out, experiment.large_maps)
        sets["large"] = _evaluate_set(experiment, stages, large, [], out / "large", show_progress)
    summary = {name: stage_summary(rows) for name, rows in sets.items()}
    document = {"settings": experiment.to_dict(), "maps": maps, "imitation": record,
                "reference": REFERENCE, "summary": summary,
                "seconds": {"training": trained, "all": time.perf_counter() - began},
                "stages": [{"label": label, "weights": str(weights), "changes": changes}
                           for label, weights, changes in stages],
                "episodes": {name: [{k: v for k, v in r.items() if k != "curve"} for r in rows]
                             for name, rows in sets.items()}}
    write_json(out / "imitation_stages.json", document)
    if results is not None:
        write_json(Path(results), document)
    write_text(out / "imitation_stages.md", format_tables(summary))
    return summary


def format_tables(summary: dict[str, dict[str, dict[str, Any]]]) -> str:
    """Every map set's table (:func:`format_stage_table`) under its name."""
    titles = {"evaluation": "evaluation houses", "large": "large houses"}
    return "\n".join(f"### {titles.get(name, name)}\n\n{format_stage_table(table)}"
                      for name, table in summary.items())
