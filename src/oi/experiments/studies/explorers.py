"""The classic explorers compared on houses they were not tuned on: paired path lengths and speed.

``oi bench explorers`` runs this. Every policy explores the same maps from the same starts
(``reset(seed=k)``, ``k < starts``), with the step cap raised to ``max_steps``, on up to three
sets of maps:

* the *evaluation houses* (:func:`oi.envs.exploration.maps.evaluation_houses`, seeds disjoint
  from the training houses the explorers' settings were chosen on);
* the *large houses* (:func:`oi.envs.exploration.generator.large_house`: irregular outlines, a
  branching corridor, open-plan rooms, 10 to 24 rooms, about 420 to 1,160 m² free), written to
  a temporary folder as HouseExpo JSON and read back, as a user's plans would be;
* a folder of map files (``maps``), e.g. real HouseExpo plans.

The figure of merit is the path length (metres) to the coverage threshold (95% of the reachable
free area). On each set the *strongest* classic rule is the one with the shortest mean path
(the lookahead, a slow reference, is not a candidate); every policy is paired against it, episode
by episode: ``path / path_strongest - 1`` averaged over the episodes (and the ratio of the
totals), with paired percentile bootstrap 95% intervals (episodes resampled with replacement, the
same resample for both policies). The lookahead runs on the first ``lookahead_episodes`` episodes
of each set only and is paired with the strongest rule on those episodes. Wall time per episode
(the explorer's planning and the environment's steps, reset included) is reported per policy.

Speed (on the evaluation houses): whole-episode environment steps per second of each explorer
(its planning included), against the environment alone (random collision-free moves, the same
houses), and under the planner options run by :class:`oi.options.OptionsWrapper` (every option's
initiation is evaluated at every step, as a meta-policy needs): always ``gain_rate`` (the same
trajectory as ``frontier-gain``), and a random available option at every natural end.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.formats import MAP_SUFFIXES, write_houseexpo
from oi.envs.exploration.generator import large_house, large_house_seeds
from oi.envs.exploration.maps import evaluation_seeds
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.lookahead import LookaheadExplorer
from oi.explorers.registry import BEST_CLASSIC, RandomExplorer, make_explorer
from oi.options.library.planners import planner_options
from oi.options.wrapper import OptionsWrapper

#: The classic rules compared, in table order (name -> row label).
CLASSIC: dict[str, str] = {
    "frontier-nearest": "nearest frontier (Yamauchi 1997, first shipped)",
    "nearest-switch": "nearest target + early switch",
    "gain-minus-distance": "gain - λ·distance (λ = 0.5 m²/m)",
    "gain-per-distance": "gain / distance",
    "frontier-gain-clusters": "gain / distance + switch, cluster targets",
    "frontier-gain-nodes": "gain / distance + switch, frontier nodes",
    "frontier-tour": "tour (NN + 2-opt) over regions, first stop",
    "frontier-tour-clusters": "tour over 1 m frontier pieces, first stop",
    "frontier-tour-gain": "gain / (distance + 0.25 tour detour) + switch",
}
#: Rules run only when named in ``policies`` (name -> row label): never the strongest classic,
#: paired against it like the others.
ON_REQUEST: dict[str, str] = {
    "frontier-predicted-gain": "predicted gain / distance + switch (learned map)",
}
#: The slow reference, run on a subset of each set.
LOOKAHEAD = "lookahead"


def paired_reduction(
    baseline: np.ndarray, other: np.ndarray, rng: np.random.Generator, resamples: int = 10_000
) -> dict[str, float]:
    """Mean of ``1 - other / baseline`` over episodes, with a paired bootstrap 95% interval.

    Args:
        baseline, other: ``float[n]`` path lengths of the same episodes (positive).
        rng: Draws the resamples.
        resamples: Bootstrap resamples.

    Returns:
        ``{"mean", "ci95_low", "ci95_high", "episodes"}`` (fractions, not percent).
    """
    if baseline.shape != other.shape or baseline.size == 0:
        raise ValueError(f"need two equal, non-empty samples, got {baseline.shape} and {other.shape}")
    reduction = 1.0 - other / baseline
    index = rng.integers(0, reduction.size, size=(resamples, reduction.size))
    boot = reduction[index].mean(axis=1)
    low, high = np.percentile(boot, [2.5, 97.5])
    return {"mean": float(reduction.mean()), "ci95_low": float(low), "ci95_high": float(high),
            "episodes": int(reduction.size)}


def paired_difference(
    reference: np.ndarray, other: np.ndarray, rng: np.random.Generator, resamples: int = 10_000
) -> dict[str, float]:
    """How much longer ``other`` is than ``reference`` on the same episodes, two ways.

    Per episode: the mean of ``other / reference - 1``; in total: ``sum(other) / sum(reference)
    - 1``. Both with a paired percentile bootstrap 95% interval (the same resamples of the
    episodes for both).

    Args:
        reference, other: ``float[n]`` path lengths of the same episodes (positive).
        rng: Draws the resamples.
        resamples: Bootstrap resamples.

    Returns:
        ``{"mean", "ci95_low", "ci95_high", "total", "total_ci95_low", "total_ci95_high",
        "episodes"}`` (fractions, not percent; positive: ``other`` is longer).

    Raises:
        ValueError: samples of different shapes, or empty.
    """
    if reference.shape != other.shape or reference.size == 0:
        raise ValueError(f"need two equal, non-empty samples, got {reference.shape} and {other.shape}")
    ratio = other / reference - 1.0
    index = rng.integers(0, ratio.size, size=(resamples, ratio.size))
    boot = ratio[index].mean(axis=1)
    totals = other[index].sum(axis=1) / reference[index].sum(axis=1) - 1.0
    low, high = np.percentile(boot, [2.5, 97.5])
    t_low, t_high = np.percentile(totals, [2.5, 97.5])
    return {"mean": float(ratio.mean()), "ci95_low": float(low), "ci95_high": float(high),
            "total": float(other.sum() / reference.sum() - 1.0), "total_ci95_low": float(t_low),
            "total_ci95_high": float(t_high), "episodes": int(ratio.size)}


def map_files(directory: str | Path) -> list[str]:
    """The map files (``.json``, ``.png``, ``.txt``) of a folder, sorted by name.

    Raises:
        ConfigError: not a folder, or no map file in it.
    """
    folder = Path(directory)
    if not folder.is_dir():
        raise ConfigError(
            f"maps {str(directory)!r}: not a folder; expected a folder of map files {list(MAP_SUFFIXES)}"
        )
    files = sorted(str(p) for p in folder.iterdir() if p.suffix.lower() in MAP_SUFFIXES and p.is_file())
    if not files:
        raise ConfigError(f"maps {str(directory)!r}: no map file ({', '.join(MAP_SUFFIXES)}) in the folder")
    return files


def write_large_houses(directory: str | Path, count: int) -> list[Path]:
    """Write the first ``count`` large houses as HouseExpo JSON files ``large-SEED.json``.

    Returns:
        The paths written, in seed order.
    """
    folder = Path(directory)
    paths = []
    for seed in large_house_seeds(count):
        path = folder / f"large-{seed}.json"
        write_houseexpo(large_house(seed), path)
        paths.append(path)
    return paths


def compare_explorers(
    houses: int = 20,
    starts: int = 3,
    max_steps: int = 10_000,
    lookahead_episodes: int = 10,
    seed: int = 0,
    speed_steps: int = 3000,
    progress: Callable[[str], None] | None = None,
    *,
    large_houses: int = 10,
    large_starts: int = 1,
    large_lookahead_episodes: int = 1,
    maps: str | None = None,
    maps_starts: int = 1,
    policies: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """Path lengths to 95% coverage of the classic explorers, paired against the strongest.

    Args:
        houses: Evaluation houses (the first ``houses`` of the evaluation set; 0: none).
        starts: Starts per evaluation house (reset seeds ``0 .. starts - 1``).
        max_steps: Step cap of every episode.
        lookahead_episodes: Episodes of the evaluation houses (the first ones, house by house)
            the lookahead planner runs on; 0 to leave it out.
        seed: Seed of the bootstrap and of the random policies.
        speed_steps: Steps of the environment alone per evaluation house, for the speed baseline.
        progress: Called with a line after each episode.
        large_houses: Large houses (:func:`oi.envs.exploration.generator.large_house`; 0: none).
        large_starts: Starts per large house.
        large_lookahead_episodes: Episodes of the large houses the lookahead runs on.
        maps: A folder of map files to run on as well (None: none).
        maps_starts: Starts per map of that folder.
        policies: The classic rules to run (default: all of :data:`CLASSIC`; those of
            :data:`ON_REQUEST` only when named).

    Returns:
        A JSON-ready report: ``sets`` (per set of maps: its ``episodes``, one row per policy and
        episode; its ``summary`` per policy; the ``strongest`` rule; every policy paired
        against it; the lookahead on its subset), ``lookahead_choices``, ``speed`` and the
        settings.

    Raises:
        ConfigError: an unknown policy, no set of maps, or a folder without maps.
    """
    names = list(CLASSIC) if policies is None else list(policies)
    unknown = [n for n in names if n not in CLASSIC and n not in ON_REQUEST]
    if unknown or not names:
        raise ConfigError(f"unknown classic rule(s) {unknown}; expected some of {[*CLASSIC, *ON_REQUEST]}")
    if houses == 0 and large_houses == 0 and maps is None:
        raise ConfigError("nothing to run: give evaluation houses, large houses or a folder of maps")
    rng = np.random.default_rng(seed)
    choices: list[tuple[int, float]] = []
    speed: dict[str, list[float]] = {}
    sets: dict[str, Any] = {}
    folder_files = map_files(maps) if maps is not None else []
    if houses:
        plans = [f"house-{h}" for h in evaluation_seeds(houses)]
        rows = _run_set("evaluation", plans, starts, names, max_steps, lookahead_episodes, seed, choices,
                        speed, progress, speed_steps=speed_steps)
        sets["evaluation"] = {"maps": plans, "starts": starts, **_analyse(rows, names, rng)}
    if large_houses:
        with tempfile.TemporaryDirectory(prefix="oi-large-houses-") as tmp:
            paths = [str(p) for p in write_large_houses(tmp, large_houses)]
            rows = _run_set("large", paths, large_starts, names, max_steps, large_lookahead_episodes, seed,
                            choices, None, progress)
        for row in rows:
            row["map"] = Path(row["map"]).stem
        sets["large"] = {"maps": [Path(p).stem for p in paths], "starts": large_starts,
                         "seeds": large_house_seeds(large_houses), **_analyse(rows, names, rng)}
    if folder_files:
        rows = _run_set("maps", folder_files, maps_starts, names, max_steps, 0, seed, choices, None, progress)
        sets["maps"] = {"maps": folder_files, "starts": maps_starts, "folder": str(maps),
                        **_analyse(rows, names, rng)}
    return {
        "settings": {"houses": houses, "starts": starts, "max_steps": max_steps,
                     "lookahead_episodes": lookahead_episodes, "large_houses": large_houses,
                     "large_starts": large_starts, "large_lookahead_episodes": large_lookahead_episodes,
                     "maps": maps, "maps_starts": maps_starts, "seed": seed, "policies": names,
                     "frontier_gain_is": BEST_CLASSIC},
        "sets": sets,
        "lookahead_choices": lookahead_choices(choices, 4),
        "speed": {name: {"steps": int(s), "seconds": round(t, 3), "steps_per_second": round(s / t, 1)}
                  for name, (s, t) in speed.items() if t > 0},
    }


def _run_set(
    label: str,
    plans: list[str],
    starts: int,
    names: list[str],
    max_steps: int,
    lookahead_episodes: int,
    seed: int,
    choices: list[tuple[int, float]],
    speed: dict[str, list[float]] | None,
    progress: Callable[[str], None] | None,
    *,
    speed_steps: int = 0,
) -> list[dict[str, Any]]:
    """Every policy on every map of a set from every start; one row per policy and episode."""
    rows: list[dict[str, Any]] = []
    episode = 0
    for plan in plans:
        env = ExplorationEnv(map_name=plan, max_steps=max_steps)
        for start in range(starts):
            policies = [*names, LOOKAHEAD] if episode < lookahead_episodes else names
            for name in policies:
                began = time.perf_counter()
                explorer = make_explorer(name, env, seed=seed)
                recorder = NewAreaRecorder(explorer)
                result = run_episode(env, recorder, seed=start)
                elapsed = time.perf_counter() - began
                rows.append({"policy": name, "map": plan, "start": start, "episode": episode,
                             "seconds": round(elapsed, 4), **result.to_dict(), **recorder.breakdown()})
                if isinstance(explorer, LookaheadExplorer):
                    choices += explorer.choices
                if speed is not None:
                    speed.setdefault(name, [0.0, 0.0])
                    speed[name][0] += result.steps
                    speed[name][1] += elapsed
            if progress is not None:
                paths = {r["policy"]: r["path_length"] for r in rows if r["episode"] == episode}
                shown = ", ".join(f"{k} {v:.1f} m" for k, v in paths.items())
                progress(f"{label} {Path(plan).stem} start {start}: {shown}")
            episode += 1
        if speed is not None:
            _speed_of_env_and_options(env, starts, speed_steps, seed, speed)
    return rows


#: A run of at least this many consecutive steps that reveal nothing is a *backtrack* (5 m at the
#: default 0.5 m step): the robot crossing known space to reach a target left behind.
BACKTRACK_STEPS: int = 10


class NewAreaRecorder:
    """A policy that passes every call to ``policy`` and records the free area each step revealed
    (``info["new_area"]``), to tell where a path's length goes (see :meth:`breakdown`).

    Attributes:
        policy: The wrapped policy; ``new_area``: free pixels revealed by each step so far.
    """

    def __init__(self, policy: Callable[[Any, dict[str, Any]], int]) -> None:
        self.policy = policy
        self.new_area: list[int] = []
        self._calls = 0

    @property
    def done(self) -> bool:
        """The wrapped policy's ``done`` (False when it has none)."""
        return bool(getattr(self.policy, "done", False))

    def __call__(self, observation: Any, info: dict[str, Any]) -> int:
        if self._calls:  # the first call sees the reset's scan, not a step's
            self.new_area.append(int(info["new_area"]))
        self._calls += 1
        return self.policy(observation, info)

    def breakdown(self) -> dict[str, int]:
        """``idle_steps``: steps that revealed no free pixel; ``backtrack_steps``: those of them in
        runs of at least :data:`BACKTRACK_STEPS`; ``backtracks``: the number of such runs (the
        last step's info is not seen by the policy, so it is not counted)."""
        idle = np.array(self.new_area, dtype=np.int64) == 0
        runs: list[int] = []
        length = 0
        for blank in [*idle.tolist(), False]:
            if blank:
                length += 1
            elif length:
                runs.append(length)
                length = 0
        long_runs = [n for n in runs if n >= BACKTRACK_STEPS]
        return {"idle_steps": int(idle.sum()), "backtrack_steps": int(sum(long_runs)),
                "backtracks": len(long_runs)}


def _analyse(rows: list[dict[str, Any]], names: list[str], rng: np.random.Generator) -> dict[str, Any]:
    """Summary per policy, the strongest classic rule, and every policy paired against it."""
    by = {(r["policy"], r["episode"]): r for r in rows}
    episodes = sorted({r["episode"] for r in rows})
    summary: dict[str, Any] = {}
    for name in [*names, LOOKAHEAD]:
        mine = [by[(name, e)] for e in episodes if (name, e) in by]
        if mine:
            summary[name] = {
                "episodes": len(mine),
                "success": sum(r["success"] for r in mine),
                "collisions": sum(r["collisions"] for r in mine),
                "mean_path_m": round(float(np.mean([r["path_length"] for r in mine])), 2),
                "mean_steps": round(float(np.mean([r["steps"] for r in mine])), 1),
                "seconds_per_episode": round(float(np.mean([r["seconds"] for r in mine])), 4),
            }
            if all("idle_steps" in r for r in mine):
                steps = max(sum(r["steps"] for r in mine), 1)
                summary[name]["idle_share"] = round(sum(r["idle_steps"] for r in mine) / steps, 4)
                summary[name]["backtrack_share"] = round(sum(r["backtrack_steps"] for r in mine) / steps, 4)
                backtracks = float(np.mean([r["backtracks"] for r in mine]))
                summary[name]["backtracks_per_episode"] = round(backtracks, 2)
    classic = [n for n in names if n in CLASSIC] or names
    full = [n for n in classic if summary[n]["success"] == summary[n]["episodes"]] or classic
    strongest = min(full, key=lambda n: (summary[n]["mean_path_m"], names.index(n)))

    def common(a: str, b: str) -> list[int]:
        return [e for e in episodes
                if (a, e) in by and (b, e) in by and by[(a, e)]["success"] and by[(b, e)]["success"]]

    against: dict[str, Any] = {}
    for name in [*names, LOOKAHEAD]:
        if name == strongest or name not in summary:
            continue
        shared = common(strongest, name)
        if shared:
            ref = np.array([by[(strongest, e)]["path_length"] for e in shared])
            other = np.array([by[(name, e)]["path_length"] for e in shared])
            against[name] = paired_difference(ref, other, rng)
    return {"episodes": rows, "summary": summary, "strongest": strongest, "longer_than_strongest": against}


def lookahead_choices(choices: list[tuple[int, float]], candidates: int) -> dict[str, Any]:
    """How the lookahead's gain is spread over its decisions: the share of decisions (with more
    than one candidate) at which it took each rank of the classic rule, and the simulated steps
    its choice saved against the rule's best, on average over all decisions and over those where
    it departed from the rule."""
    if not choices:
        return {"decisions": 0}
    ranks = np.array([r for r, _ in choices])
    saved = np.array([s for _, s in choices], float)
    departed = ranks > 0
    return {
        "decisions": len(choices),
        "rank_share": [round(float(np.mean(ranks == k)), 4) for k in range(candidates)],
        "mean_saved_steps": round(float(saved.mean()), 3),
        "mean_saved_steps_when_departing": (round(float(saved[departed].mean()), 2)
                                            if departed.any() else None),
    }


def _speed_of_env_and_options(
    env: ExplorationEnv, starts: int, steps: int, seed: int, speed: dict[str, list[float]]
) -> None:
    """Add the environment alone and the planner options' steps and seconds on this house."""
    policy = RandomExplorer(seed)
    _, info = env.reset(seed=0)
    began = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(policy(None, info))
        if terminated or truncated:
            _, info = env.reset()
    speed.setdefault("environment alone (random moves)", [0.0, 0.0])
    speed["environment alone (random moves)"][0] += steps
    speed["environment alone (random moves)"][1] += time.perf_counter() - began
    wrapped = OptionsWrapper(env, planner_options)
    chooser = np.random.default_rng(seed)
    for label, always in (("planner options: always gain_rate", True),
                          ("planner options: random option at each natural end", False)):
        for start in range(starts):
            _, info = wrapped.reset(seed=start)
            began = time.perf_counter()
            n = 0
            running = -1
            while True:
                available = np.flatnonzero(info["option_available"])
                if running < 0:
                    if always:
                        if not info["option_available"][0]:
                            break
                        running = 0
                    else:
                        running = int(chooser.choice(available))
                _, _, terminated, truncated, info = wrapped.step(running)
                n += 1
                if info["option_finished"]:
                    running = -1
                if terminated or truncated:
                    break
            speed.setdefault(label, [0.0, 0.0])
            speed[label][0] += n
            speed[label][1] += time.perf_counter() - began


_SET_TITLES = {"evaluation": "evaluation houses", "large": "large houses", "maps": "maps of the folder"}


def format_report(report: dict[str, Any]) -> str:
    """The comparison (per set of maps) and speed tables as text."""
    lines = []
    s = report["settings"]
    best = s["frontier_gain_is"]
    for key, block in report["sets"].items():
        episodes = len({r["episode"] for r in block["episodes"]})
        lines.append(f"{_SET_TITLES[key]}: {len(block['maps'])} maps x {block['starts']} starts "
                     f"({episodes} episodes), step cap {s['max_steps']}; path length to 95% coverage")
        lines.append(f"{'policy':50s} {'success':>8s} {'collisions':>10s} {'mean path (m)':>13s} "
                     f"{'s/episode':>9s} {'idle':>5s} {'back':>5s}  "
                     "longer than the strongest per episode [95% CI]; in total [95% CI]")
        for name, row in block["summary"].items():
            label = CLASSIC.get(name, ON_REQUEST.get(name, "lookahead (subset)"))
            if name == best:
                label += " = frontier-gain"
            diff = block["longer_than_strongest"].get(name)
            if name == block["strongest"]:
                text = "the strongest"
            elif diff is None:
                text = ""
            else:
                text = (f"{100 * diff['mean']:+5.1f}% [{100 * diff['ci95_low']:+.1f}, "
                        f"{100 * diff['ci95_high']:+.1f}]; {100 * diff['total']:+.1f}% "
                        f"[{100 * diff['total_ci95_low']:+.1f}, {100 * diff['total_ci95_high']:+.1f}] "
                        f"(n={diff['episodes']})")
            shares = (f"{100 * row['idle_share']:>4.0f}% {100 * row['backtrack_share']:>4.0f}%"
                      if "idle_share" in row else f"{'':>5s} {'':>5s}")
            lines.append(f"{label:50s} {row['success']:>4d}/{row['episodes']:<3d} {row['collisions']:>10d} "
                         f"{row['mean_path_m']:>13.1f} {row['seconds_per_episode']:>9.2f} {shares}  {text}")
        lines.append(f"idle: share of the steps that revealed nothing; back: share in runs of at least "
                     f"{BACKTRACK_STEPS} such steps (backtracks)")
        lines.append("")
    picks = report.get("lookahead_choices", {})
    if picks.get("decisions"):
        shares = ", ".join(f"{k + 1}: {100 * v:.0f}%" for k, v in enumerate(picks["rank_share"]))
        lines.append(f"lookahead's choices at {picks['decisions']} decisions, by rank of gain / distance: "
                     f"{shares}; steps saved per decision {picks['mean_saved_steps']:.2f}, per departure "
                     f"from the rule {picks['mean_saved_steps_when_departing']}")
    if report["speed"]:
        lines.append("whole-episode environment steps per second (evaluation houses):")
        for name, row in report["speed"].items():
            lines.append(f"  {name:55s} {row['steps_per_second']:>9.0f}")
    return "\n".join(lines)
