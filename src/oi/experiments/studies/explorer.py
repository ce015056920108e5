"""Learned exploration over planner options, judged on maps it never saw against the classic
explorers (``oi reproduce explorer``).

The learned agents train on a new generated house every episode (the training seeds of
:mod:`oi.envs.exploration.maps`) and are evaluated on the evaluation set (house seeds disjoint
from training by construction) or on any folder of maps, from several starts each, beside:

* the nearest-frontier explorer (Yamauchi 1997) and the gain / distance explorer with its early
  switch (Gonzalez-Banos and Latombe 2002): the best classic rule;
* the lookahead planner (simulates the best targets to the end of the episode), on the maps its
  run time allows: an estimate of the headroom over the best classic rule.

Learned policies: Option-Interruption over the planner options (:mod:`oi.options.library.planners`),
No-Interruption over the same options, Option-Interruption over the paper's move options, and the
paper's AC baseline. Every episode records its coverage after every step against the path
length, so the table gives success (95% coverage), path length and steps to 95%, collisions, and
the area under coverage against path length; paired differences with the gain / distance
explorer come with 95% bootstrap intervals over maps x starts.

A run keeps its state in its output folder (run folders of the learned agents, one JSON per
policy and map of evaluation episodes) and continues where it stopped when started again.
"""

from __future__ import annotations

import dataclasses
import json
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from oi.errors import ConfigError
from oi.utils.atomic import write_json, write_text
from oi.utils.numbers import MAX_SEED, check_integer, plain_fields

#: The gain / distance explorer, the best classic rule, against which every policy is paired.
BEST_CLASSIC = "frontier-gain"
#: Path lengths (m) on which coverage curves are sampled: every metre up to this.
CURVE_METRES = 600


@dataclass(frozen=True)
class LearnedPolicy:
    """A learned explorer: which agent, which options, what it sees.

    Attributes:
        name: Its name in the table.
        agent: ``"oi"`` or ``"ac"``.
        options: The option library (Option-Interruption).
        observation: The environment's ``observation`` setting.
        fields: Fields of the agent's config.
        share: Its share of the training frames.
        optional: Run only when named (``--policies``): variants beside the table's rows.
        key: Its short name for ``--policies`` (the full name works too).
    """

    name: str
    agent: str
    options: str
    observation: str
    fields: dict[str, Any]
    share: float
    optional: bool = False
    key: str = ""

    @property
    def sampled_too(self) -> bool:
        """Also evaluated sampled: the policies over planner options (the move-option and AC
        rows only greedily, to keep the default size within an hour)."""
        return self.options.startswith("planners")


#: A prior for the ``gain_rate`` planner option (the first of 12: π ≈ 0.83 for it at the start),
#: so the learned explorer starts as the best classic explorer and learns where to depart from it.
PLANNER_PRIOR = (4.0, *([0.0] * 11))

#: Logits for the ranked planner options (``planners-ranked``: the 1st..4th best target by gain /
#: distance, then the four moves): π ≈ 0.68 for the best, 0.09 for each other candidate, 0.01 for
#: each move, so the agent starts near the classic rule and tries the lookahead's other candidates.
RANKED_PRIOR = (4.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0, 0.0)

LEARNED: tuple[LearnedPolicy, ...] = (
    LearnedPolicy("OI over planner options", "oi", "planners", "paper+global+trail",
                  {"option_prior": PLANNER_PRIOR, "initial_termination": 0.1, "entropy_coef": 0.01},
                  0.45, key="oi-planners"),
    LearnedPolicy("No-Interruption over planner options", "oi", "planners", "paper+global+trail",
                  {"option_prior": PLANNER_PRIOR, "interruption": False, "entropy_coef": 0.01}, 0.25,
                  key="noint-planners"),
    LearnedPolicy("OI over move options (the paper's)", "oi", "moves", "paper", {}, 0.15, key="oi-moves"),
    LearnedPolicy("AC (the paper's baseline)", "ac", "moves", "paper", {}, 0.15, key="ac"),
    LearnedPolicy("OI over planner options, uniform start", "oi", "planners", "paper+global+trail",
                  {}, 0.45, optional=True, key="oi-planners-uniform"),
    LearnedPolicy("OI over planner options, long horizon", "oi", "planners", "paper+global+trail",
                  {"option_prior": PLANNER_PRIOR, "initial_termination": 0.1, "entropy_coef": 0.02,
                   "gamma": 0.998}, 0.45, optional=True, key="oi-planners-long"),
    LearnedPolicy("OI over ranked planner options, long horizon", "oi", "planners-ranked",
                  "paper+global+trail",
                  {"option_prior": RANKED_PRIOR, "initial_termination": 0.1, "entropy_coef": 0.01,
                   "gamma": 0.998}, 0.45, optional=True, key="oi-ranked-long"),
    LearnedPolicy("OI over ranked planner options, long horizon, scaled advantages", "oi",
                  "planners-ranked", "paper+global+trail",
                  {"option_prior": RANKED_PRIOR, "initial_termination": 0.1, "entropy_coef": 0.01,
                   "gamma": 0.998, "advantage_scale": "batch_rms"}, 0.45, optional=True,
                  key="oi-ranked-scaled"),
    LearnedPolicy("OI over ranked planner options, long horizon, scaled advantages, slow", "oi",
                  "planners-ranked", "paper+global+trail",
                  {"option_prior": RANKED_PRIOR, "initial_termination": 0.1, "entropy_coef": 0.05,
                   "gamma": 0.998, "advantage_scale": "batch_rms", "learning_rate": 2.5e-5}, 0.45,
                  optional=True, key="oi-ranked-slow"),
    LearnedPolicy("OI over ranked planner options, candidates shown", "oi", "planners-ranked",
                  "paper+global+trail+targets",
                  {"option_prior": RANKED_PRIOR, "initial_termination": 0.1, "entropy_coef": 0.05,
                   "gamma": 0.998, "advantage_scale": "batch_rms", "learning_rate": 2.5e-5}, 0.45,
                  optional=True, key="oi-ranked-seen"),
)
#: The classic explorers (:func:`oi.explorers.registry.make_explorer` names) and their labels.
CLASSIC: dict[str, str] = {
    "frontier-nearest": "nearest frontier (classic)",
    "frontier-gain": "gain / distance + early switch (best classic)",
    "lookahead": "lookahead planner (reference, slow)",
}


def policy_keys() -> set[str]:
    """The short names ``--policies`` takes: the learned policies' keys and the classic explorers'."""
    return {p.key for p in LEARNED} | set(CLASSIC)


@dataclass(frozen=True)
class ExplorerSettings:
    """The size of the experiment.

    Attributes:
        frames: Training frames of all learned agents together (shared by ``LearnedPolicy.share``).
        workers: Environments of each A2C learner.
        eval_maps: Houses of the evaluation set (or the first of ``maps_dir``).
        eval_starts: Starts per house (reset seeds ``0 .. eval_starts - 1``).
        lookahead_maps: Houses on which the lookahead planner runs (the first ones).
        seed: Master seed of training.
        maps_dir: Evaluate on this folder of map files instead of the evaluation set.
        policies: Which policies to run (names of :data:`LEARNED` and keys of :data:`CLASSIC`);
            empty: all.
    """

    frames: int = 900_000
    workers: int = 16
    eval_maps: int = 20
    eval_starts: int = 5
    lookahead_maps: int = 4
    seed: int = 0
    maps_dir: str | None = None
    policies: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        plain_fields(self)
        for name in ("frames", "workers", "eval_maps", "eval_starts"):
            check_integer(name, getattr(self, name), 1)
        check_integer("lookahead_maps", self.lookahead_maps, 0)
        check_integer("seed", self.seed, 0, MAX_SEED)
        if self.maps_dir is not None and (not isinstance(self.maps_dir, str) or not self.maps_dir):
            raise ConfigError(f"maps_dir must name a folder of map files, got {self.maps_dir!r}")
        unknown = sorted(set(self.policies) - policy_keys() - {p.name for p in LEARNED})
        if unknown:
            raise ConfigError(f"unknown policies {unknown}; expected some of {sorted(policy_keys())} "
                              "(or a learned policy's full name)")
        from oi.agents.deep.config import MAX_WORKERS
        from oi.envs.exploration.config import MAX_EPISODE_STEPS
        from oi.envs.exploration.maps import EVAL_SET_SIZE
        from oi.experiments.budget import check_exploration_steps, check_frames

        check_integer("workers", self.workers, 1, MAX_WORKERS)
        check_frames(self.frames, f"--frames {self.frames:,}", "lower --frames")
        if self.maps_dir is None:
            check_integer("eval_maps", self.eval_maps, 1, EVAL_SET_SIZE)
        policies = len(self.policies) or len(CLASSIC) + sum(not p.optional for p in LEARNED)
        episodes = self.eval_maps * self.eval_starts * 2 * policies  # learned ones also sampled
        check_exploration_steps(episodes * MAX_EPISODE_STEPS,
                                f"--eval-maps {self.eval_maps} x --eval-starts {self.eval_starts} "
                                f"x {2 * policies} policy rows x a step cap of {MAX_EPISODE_STEPS:,}",
                                "lower --eval-maps or --eval-starts")


#: Named sizes: ``small`` runs in minutes, ``default`` in about an hour on 2 cores.
SIZES: dict[str, ExplorerSettings] = {
    "small": ExplorerSettings(frames=24_000, workers=8, eval_maps=3, eval_starts=2, lookahead_maps=1),
    "default": ExplorerSettings(),
}


def _wants(settings: ExplorerSettings, name: str) -> bool:
    learned = next((p for p in LEARNED if p.name == name), None)
    if settings.policies:
        return name in settings.policies or (learned is not None and learned.key in settings.policies)
    return learned is None or not learned.optional


def maps_of(settings: ExplorerSettings) -> list[str]:
    """The evaluation maps: ``house-SEED`` names of the evaluation set, or the folder's files."""
    if settings.maps_dir is not None:
        from oi.envs.exploration.formats import MAP_SUFFIXES

        folder = Path(settings.maps_dir)
        if not folder.is_dir():
            raise ConfigError(f"--maps {settings.maps_dir!r} is not a folder of map files")
        files = sorted(str(p) for p in folder.iterdir() if p.suffix.lower() in MAP_SUFFIXES)
        if not files:
            raise ConfigError(f"--maps {settings.maps_dir!r} holds no map files ({', '.join(MAP_SUFFIXES)})")
        return files[: settings.eval_maps]
    from oi.envs.exploration.maps import evaluation_seeds

    return [f"house-{s}" for s in evaluation_seeds(settings.eval_maps)]


def check_maps(settings: ExplorerSettings) -> list[str]:
    """The evaluation maps (:func:`maps_of`), each read and checked: a folder given by
    ``--maps`` whose files are not all usable maps is refused before any training.

    Raises:
        ConfigError or MapError: naming the folder or the file.
    """
    maps = maps_of(settings)
    if settings.maps_dir is not None:
        from oi.envs.exploration.env import ExplorationEnv

        for path in maps:
            ExplorationEnv(map_name=path).reset(seed=0)  # read, rasterised, a start found
    return maps


# --------------------------------------------------------------------------- training
def _run_config(policy: LearnedPolicy, settings: ExplorerSettings, frames: int) -> Any:
    from oi.agents.deep.config import RunConfig

    return RunConfig(env_kwargs={"maps": "generated", "observation": policy.observation},
                     options=policy.options, max_episode_steps=0, workers=settings.workers,
                     mode="sync", total_frames=frames, seed=settings.seed, threads=0)


def train_policy(policy: LearnedPolicy, settings: ExplorerSettings, out: Path,
                 show_progress: bool = True) -> Path:
    """Train (or finish training) one learned explorer; returns its run folder."""
    from oi.agents.deep.config import agent_config
    from oi.runners.checkpoint import load_checkpoint
    from oi.runners.train import resume, train

    frames = max(int(settings.frames * policy.share), settings.workers * 5)
    runs = out / "runs"
    marker = out / "runs" / f"{slug(policy.name)}.json"
    if marker.is_file():
        folder = Path(json.loads(marker.read_text())["folder"])
        state = load_checkpoint(folder / "checkpoint.pt") if (folder / "checkpoint.pt").is_file() else None
        if state is not None and state["counters"]["frames"] >= frames:
            return folder
        if state is not None:
            resume(folder, show_progress=show_progress)
            return folder
    agent = agent_config(policy.agent, **policy.fields)
    run = _run_config(policy, settings, frames)
    created, _ = train(agent, run, runs, show_progress=show_progress)
    write_json(marker, {"folder": str(created.path), "policy": policy.name})
    return Path(created.path)


# --------------------------------------------------------------------------- evaluation
def _sample_curve(path: Sequence[float], coverage: Sequence[float]) -> list[float]:
    """Coverage after every metre of path (the last value carried on)."""
    path_a, cov_a = np.asarray(path, float), np.asarray(coverage, float)
    if path_a.size == 0:
        return [0.0] * (CURVE_METRES + 1)
    grid = np.arange(CURVE_METRES + 1, dtype=float)
    index = np.searchsorted(path_a, grid, side="right") - 1
    return [float(cov_a[i]) if i >= 0 else float(cov_a[0]) for i in index]


def _episode_figures(path: Sequence[float], coverage: Sequence[float], steps: int, collisions: int,
                     threshold: float) -> dict[str, Any]:
    cov = np.asarray(coverage, float)
    reached = np.flatnonzero(cov >= threshold)
    first = int(reached[0]) if reached.size else None
    return {
        "success": first is not None,
        "steps_to_95": None if first is None else first + 1,
        "path_to_95": None if first is None else float(path[first]),
        "steps": steps,
        "path_length": float(path[-1]) if len(path) else 0.0,
        "collisions": collisions,
        "coverage": float(cov[-1]) if cov.size else 0.0,
        "curve": _sample_curve(path, coverage),
    }


def classic_episode(name: str, map_name: str, start: int,
                    factory: Callable[[Any, int], Any] | None = None) -> dict[str, Any]:
    """One episode of a classic explorer on ``map_name`` from ``reset(seed=start)``
    (``factory(env, start)``: another explorer than :func:`oi.explorers.registry.make_explorer`'s
    ``name``, e.g. the imitation teacher)."""
    import gymnasium as gym

    import oi  # noqa: F401  (registers the environments)
    from oi.explorers.episode import run_episode
    from oi.explorers.registry import make_explorer

    env: Any = gym.make("oi/Exploration-v0", map_name=map_name).unwrapped
    explorer = make_explorer(name, env, seed=start) if factory is None else factory(env, start)
    path: list[float] = []
    coverage: list[float] = []

    def policy(observation: Any, info: dict[str, Any]) -> int:
        if "path_length" in info and info.get("steps", 0) > 0:  # the step that led here
            path.append(float(info["path_length"]))
            coverage.append(float(info["coverage"]))
        action = explorer(observation, info)
        policy.done = bool(getattr(explorer, "done", False))  # type: ignore[attr-defined]
        return action

    policy.done = False  # type: ignore[attr-defined]
    result = run_episode(env, policy, seed=start)
    if len(path) < result.steps:  # the last step's info is not asked for an action
        path.append(float(result.path_length))
        coverage.append(float(result.coverage))
    figures = _episode_figures(path, coverage, result.steps, result.collisions,
                               env.config.coverage_threshold)
    return figures


def learned_episode(model: Any, agent: Any, run: Any, map_name: str, start: int, *,
                    greedy: bool = True) -> dict[str, Any]:
    """One episode of a trained explorer on ``map_name`` from ``reset(seed=start)``."""
    from oi.experiments.evaluate import policy_episode

    kwargs = dict(run.env_kwargs)
    kwargs.pop("maps", None)
    kwargs["map_name"] = map_name
    here = dataclasses.replace(run, env_kwargs=kwargs, max_episode_steps=0)
    row = policy_episode(model, agent, here, start, greedy=greedy, trace=True)
    return _episode_figures(row["trace_path"], row["trace_coverage"], row["steps"], row["collisions"], 0.95)


def _learned(model: Any, agent: Any, run: Any, map_name: str, start: int, greedy: bool = True
             ) -> dict[str, Any]:
    return learned_episode(model, agent, run, map_name, start, greedy=greedy)


#: Suffix of the rows of learned policies deployed with their sampled behaviour.
SAMPLED = " (sampled)"


def evaluate_cached(name: str, maps: list[str], starts: int,
                    episode: Callable[[str, int], dict[str, Any]], out: Path,
                    bar: Any) -> list[dict[str, Any]]:
    """``episode(map, start)`` for every map and start of policy ``name``, each map's rows cached in
    ``out/eval/NAME/MAP.json`` (atomically), so a rerun on the same ``out`` goes on where it
    stopped; ``bar`` advances one per episode."""
    rows: list[dict[str, Any]] = []
    for map_name in maps:
        cache = out / "eval" / slug(name) / f"{slug(Path(map_name).stem)}.json"
        if cache.is_file():
            rows += json.loads(cache.read_text())
            bar.update(starts)
            continue
        mine = []
        for start in range(starts):
            row = episode(map_name, start)
            row.update(policy=name, map=map_name, start=start)
            mine.append(row)
            bar.update(1)
        write_json(cache, mine)
        rows += mine
    return rows


def reproduce_explorer(settings: ExplorerSettings, out: str | Path, *, show_progress: bool = True
                       ) -> dict[str, Any]:
    """Train the learned explorers, evaluate every policy, write ``explorer.json``,
    ``explorer.md`` and ``coverage.png`` into ``out``; returns the summary."""
    import torch
    from tqdm import tqdm

    from oi.experiments.evaluate import load_policy

    out = Path(out)
    maps = check_maps(settings)
    learned = [p for p in LEARNED if _wants(settings, p.name)]
    folders = {p.name: train_policy(p, settings, out, show_progress) for p in learned}
    torch.set_num_threads(1)
    classic = {key: (maps[: settings.lookahead_maps] if key == "lookahead" else maps)
               for key in CLASSIC if _wants(settings, key)}
    evaluated = len(learned) + sum(p.sampled_too for p in learned)
    total = settings.eval_starts * (evaluated * len(maps) + sum(len(m) for m in classic.values()))
    bar = tqdm(total=total, desc="evaluation episodes", unit="ep", disable=not show_progress)
    rows: list[dict[str, Any]] = []
    try:
        for policy in learned:
            model, agent, run = load_policy(folders[policy.name])
            rows += evaluate_cached(policy.name, maps, settings.eval_starts,
                              partial(_learned, model, agent, run), out, bar)
            if policy.sampled_too:
                rows += evaluate_cached(policy.name + SAMPLED, maps, settings.eval_starts,
                                  partial(_learned, model, agent, run, greedy=False), out, bar)
        for key, chosen in classic.items():
            if chosen:
                rows += evaluate_cached(CLASSIC[key], chosen, settings.eval_starts,
                                  partial(classic_episode, key), out, bar)
    finally:
        bar.close()
    summary = summarise(rows, CLASSIC[BEST_CLASSIC])
    document = {"settings": dataclasses.asdict(settings), "maps": maps, "summary": summary,
                "episodes": [{k: v for k, v in r.items() if k != "curve"} for r in rows]}
    write_json(out / "explorer.json", document)
    write_text(out / "explorer.md", format_table(summary))
    plot_coverage(rows, out / "coverage.png")
    return summary


# --------------------------------------------------------------------------- statistics
def _bootstrap(values: np.ndarray, rng: np.random.Generator, n: int = 2000) -> tuple[float, float]:
    if values.size == 0:
        return float("nan"), float("nan")
    boot = values[rng.integers(0, values.size, size=(n, values.size))].mean(axis=1)
    low, high = np.percentile(boot, [2.5, 97.5])
    return float(low), float(high)


def summarise(rows: list[dict[str, Any]], reference: str) -> dict[str, dict[str, Any]]:
    """Per policy: success rate, path and steps to 95% (mean over successes, 95% CI), collisions,
    the area under coverage against path length, and the paired path difference with
    ``reference`` (relative, over the episodes both finished; 95% bootstrap CI).

    Each policy's bootstrap draws come from a generator seeded by its name, so its intervals do
    not depend on which other policies the table holds."""
    by: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        by.setdefault(row["policy"], []).append(row)
    ref = {(r["map"], r["start"]): r for r in by.get(reference, [])}
    summary: dict[str, dict[str, Any]] = {}
    for name, mine in by.items():
        rng = np.random.default_rng(zlib.crc32(name.encode()))
        ok = [r for r in mine if r["success"]]
        paths = np.array([r["path_to_95"] for r in ok], float)
        steps = np.array([r["steps_to_95"] for r in ok], float)
        auc = []
        for r in mine:
            base = ref.get((r["map"], r["start"]))
            budget = 1.5 * (base["path_to_95"] if base and base["success"] else r["path_length"] or 1.0)
            metres = max(1, min(int(budget), CURVE_METRES))
            auc.append(float(np.mean(r["curve"][: metres + 1])))
        pairs = [(r["path_to_95"], ref[(r["map"], r["start"])]["path_to_95"]) for r in ok
                 if (r["map"], r["start"]) in ref and ref[(r["map"], r["start"])]["success"]]
        rel = np.array([1 - a / b for a, b in pairs], float)
        summary[name] = {
            "episodes": len(mine),
            "success_rate": len(ok) / len(mine),
            "path_to_95_m": float(paths.mean()) if paths.size else None,
            "path_to_95_ci": _bootstrap(paths, rng) if paths.size else None,
            "steps_to_95": float(steps.mean()) if steps.size else None,
            "collisions": float(np.mean([r["collisions"] for r in mine])),
            "auc": float(np.mean(auc)),
            "shorter_than_best_classic": float(rel.mean()) if rel.size else None,
            "shorter_than_best_classic_ci": _bootstrap(rel, rng) if rel.size else None,
            "paired_episodes": int(rel.size),
        }
    return summary


def format_table(summary: dict[str, dict[str, Any]]) -> str:
    """The summary as a Markdown table."""
    def pct(x: Any) -> str:
        return "-" if x is None else f"{100 * x:+.1f}%"

    def ci(x: Any) -> str:
        return "" if not x or not np.isfinite(x[0]) else f" [{100 * x[0]:+.1f}, {100 * x[1]:+.1f}]"

    lines = ["| policy | episodes | success | path to 95% (m) | steps to 95% | collisions | AUC | "
             "shorter than gain / distance (paired, 95% CI) |", "|---|---|---|---|---|---|---|---|"]
    for name, s in summary.items():
        path = "-" if s["path_to_95_m"] is None else (
            f"{s['path_to_95_m']:.1f} [{s['path_to_95_ci'][0]:.1f}, {s['path_to_95_ci'][1]:.1f}]")
        steps = "-" if s["steps_to_95"] is None else f"{s['steps_to_95']:.0f}"
        lines.append(f"| {name} | {s['episodes']} | {s['success_rate']:.0%} | {path} | {steps} | "
                     f"{s['collisions']:.1f} | {s['auc']:.3f} | {pct(s['shorter_than_best_classic'])}"
                     f"{ci(s['shorter_than_best_classic_ci'])} (n={s['paired_episodes']}) |")
    return "\n".join(lines) + "\n"


def plot_coverage(rows: list[dict[str, Any]], path: Path) -> None:
    """Mean coverage against path length, one curve per policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from oi.utils.atomic import save_figure

    fig, ax = plt.subplots(figsize=(7, 4.5))
    by: dict[str, list[list[float]]] = {}
    for row in rows:
        by.setdefault(row["policy"], []).append(row["curve"])
    longest = max((max((r["path_length"] for r in rows), default=1.0)), 1.0)
    x = np.arange(CURVE_METRES + 1)
    limit = min(int(longest) + 1, CURVE_METRES)
    for name, curves in by.items():
        ax.plot(x[:limit], np.mean(curves, axis=0)[:limit], label=f"{name} ({len(curves)} episodes)")
    ax.axhline(0.95, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("path length (m)")
    ax.set_ylabel("coverage of the reachable free area")
    ax.set_title("Exploration on houses never seen in training", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def slug(text: str) -> str:
    """``text`` as a file name: lower case, every non-alphanumeric character a dash."""
    return "".join(c if c.isalnum() else "-" for c in text.lower()).strip("-")
