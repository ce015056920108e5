"""Evaluation of a trained run as it will be used, against the frontier explorer on the same starts.

The greedy policy takes the most probable option (or action) and treats terminations as the
agent's ``greedy_termination`` says; the sampled policy draws options and terminations. Each
evaluation episode ``k`` starts from ``reset(seed=seed + k)``, the same start the frontier
explorer gets.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import EXPLORATION_ID, MAX_EPISODE_STEPS, RunConfig
from oi.agents.deep.network import build_network
from oi.errors import ConfigError
from oi.runners.checkpoint import load_checkpoint
from oi.runners.envs import EnvBatch, env_factory, network_spec
from oi.runners.run_folder import load_weights, open_run_folder
from oi.utils.atomic import write_json
from oi.utils.numbers import MAX_SEED, check_integer


def load_policy(path: str | Path, *, trust_code: bool = False) -> tuple[Any, Any, Any]:
    """The network of a run folder, its agent config and run config, weights from its checkpoint.

    Args:
        path: The run folder.
        trust_code: Allow its config.json to name modules to import (its own options factory
            or environment module; :mod:`oi.runners.trust`).

    Raises:
        CheckpointError: no run or checkpoint, a checkpoint of another agent than the run's
            config.json, or weights that do not fit the agent's network.
        UntrustedCodeError: the folder names a module to import and ``trust_code`` is false.
    """
    folder, agent, run = open_run_folder(path, trust_code=trust_code)
    state = load_checkpoint(folder.checkpoint, expected_agent=agent.agent)
    spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
    model = build_network(agent, *spec)
    load_weights(model, state, folder)
    model.eval()
    return model, agent, run


def policy_episode(
    model: torch.nn.Module, agent: Any, run: RunConfig, seed: int, *, greedy: bool = True,
    trace: bool = False, on_step: Callable[[Any], None] | None = None,
) -> dict[str, Any]:
    """One episode of the trained policy from ``reset(seed=seed)`` of the run's environment.

    Args:
        model: The network.
        agent: The agent's config.
        run: The run's config (environment, options, step cap); override its ``env_kwargs`` or
            ``map_name`` (``dataclasses.replace``) to evaluate on other maps.
        seed: The reset seed; the policy's own draws are seeded by it too.
        greedy: Deploy greedily (``agent.greedy_termination``) or sample the policy.
        trace: Also return ``trace_path`` and ``trace_coverage``: after every step (exploration).
        on_step: Called with the (unwrapped) environment after the reset and after every step
            but the last (e.g. to grab a rendered frame).
    """
    envs = EnvBatch(run, [seed], options=agent.uses_options, features=agent.uses_features)
    actor = Actor(agent, 1, torch.Generator().manual_seed(seed), greedy=greedy)
    observation = envs.reset()
    if on_step is not None:
        on_step(envs.envs[0].unwrapped)
    available, finished, features = envs.available, envs.option_finished.copy(), envs.features
    options = 0
    path: list[float] = [0.0]
    coverage: list[float] = []
    with torch.inference_mode():
        while True:
            phi = None if features is None else torch.from_numpy(features)
            out = model(torch.from_numpy(observation), phi)
            choice = actor.act(out, available, finished, observation)
            options += int(choice.option_start[0])
            step = envs.step(choice)
            if trace:
                info = envs.last_infos[0]
                path.append(float(info.get("path_length", np.nan)))
                coverage.append(float(info.get("coverage", np.nan)))
            if step.finished:
                record = step.finished[0]
                break
            if on_step is not None:
                on_step(envs.envs[0].unwrapped)
            observation, available, finished = step.observation, step.available, step.option_finished
            features = step.features
    for env in envs.envs:
        env.close()
    traced = {"trace_path": path[1:], "trace_coverage": coverage} if trace else {}
    return {
        **traced,
        "steps": record.length,
        "success": bool(record.success),
        "steps_to_threshold": record.length if record.success else None,
        "return": record.episode_return,
        "path_length": record.path_length,
        "collisions": record.collisions,
        "coverage": record.coverage,
        "options": options if agent.uses_options else None,
        "interruptions": int(actor.interruptions[0]),
    }


def frontier_episode(env: Any, seed: int, explorer: str = "frontier") -> dict[str, Any]:
    """A classic explorer's episode from the same start (:func:`oi.explorers.registry.make_explorer`;
    ``frontier`` is the best classic explorer, gain / distance with its early switch)."""
    from oi.explorers.episode import run_episode
    from oi.explorers.registry import make_explorer

    result = run_episode(env, make_explorer(explorer, env, seed=seed), seed=seed)
    steps = int(result.steps)
    success = bool(result.success)
    return {
        "steps": steps,
        "success": success,
        "steps_to_threshold": steps if success else None,
        "path_length": float(result.path_length),
        "collisions": int(result.collisions),
        "coverage": float(result.coverage),
    }


def summarise_episodes(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate and means of evaluation episodes (the ``summary`` of :func:`evaluate_run`)."""
    reached = [r["steps_to_threshold"] for r in rows if r["steps_to_threshold"] is not None]
    return {
        "episodes": len(rows),
        "success_rate": sum(bool(r["success"]) for r in rows) / len(rows),
        "mean_steps_to_threshold": float(np.mean(reached)) if reached else None,
        "mean_steps": float(np.mean([r["steps"] for r in rows])),
        "mean_path_length": float(np.mean([r["path_length"] for r in rows])),
        "mean_collisions": float(np.mean([r["collisions"] for r in rows])),
        "mean_coverage": float(np.mean([r["coverage"] for r in rows])),
    }


def _maps_to_evaluate(run: RunConfig, map_file: str | None, maps_dir: str | None) -> list[str | None]:
    """The maps of an evaluation: the run's own (None), one map, or every map file of a folder."""
    if map_file is not None and maps_dir is not None:
        raise ConfigError("give --map or --maps, not both")
    if map_file is not None:
        return [map_file]
    if maps_dir is not None:
        from oi.envs.exploration.formats import MAP_SUFFIXES

        folder = Path(maps_dir)
        if not folder.is_dir():
            raise ConfigError(f"--maps {maps_dir!r} is not a folder of map files")
        files = sorted(str(p) for p in folder.iterdir() if p.suffix.lower() in MAP_SUFFIXES)
        if not files:
            raise ConfigError(f"--maps {maps_dir!r} holds no map files ({', '.join(MAP_SUFFIXES)})")
        return list(files)
    return [None]


def check_eval_maps(run: RunConfig, map_file: str | None = None,
                    maps_dir: str | None = None) -> list[str | None]:
    """The maps an evaluation of ``run`` would use (the run's own: ``[None]``), each read once
    now, so that a bad map is refused before any episode (and before ``oi eval`` chooses a
    deployment).

    Raises:
        ConfigError: both or a bad ``map_file``/``maps_dir``, or a map that cannot be read.
    """
    maps = _maps_to_evaluate(run, map_file, maps_dir)
    for map_name in maps:
        if map_name is not None:
            env_factory(_on_map(run, map_name))().close()
    return maps


def _on_map(run: RunConfig, map_name: str | None) -> RunConfig:
    if map_name is None:
        return run
    kwargs = {k: v for k, v in run.env_kwargs.items() if k not in ("maps", "map_name")}
    kwargs["map_name"] = map_name
    return dataclasses.replace(run, env_kwargs=kwargs)


def evaluate_run(
    path: str | Path,
    *,
    episodes: int = 5,
    seed: int = 10_000,
    frontier: bool = True,
    max_episode_steps: int | None = None,
    greedy: bool = True,
    map_file: str | None = None,
    maps_dir: str | None = None,
    greedy_termination: str | None = None,
    trust_code: bool = False,
    deployment: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Evaluate a run folder and write ``eval.json`` into it.

    Args:
        path: The run folder.
        episodes: Evaluation episodes per map.
        seed: Reset seed of the first episode (``seed + k`` for episode ``k``).
        frontier: Also run the best classic explorer (gain / distance) from the same starts.
        max_episode_steps: Step cap (default: the run's).
        greedy: The greedy policy (default) or the sampled one.
        map_file: Evaluate on this map (a built-in name, ``house-SEED`` or a file) instead of the
            run's own.
        maps_dir: Evaluate on every map file of this folder.
        greedy_termination: Deploy with this greedy rule instead of the run's own.
        trust_code: See :func:`load_policy`.
        deployment: Why this policy is deployed (recorded as ``deployment``; ``oi eval`` passes
            the run's ``deployment.json`` choice, :mod:`oi.experiments.run_deployment`).

    Returns:
        ``{"agent": ..., "episodes": [...], "summary": {...}, "frontier": {...} | None,
        "deployment": {...} | None}``.
    """
    episodes = check_integer("episodes", episodes, 1)
    seed = check_integer("seed", seed, 0, MAX_SEED)
    if max_episode_steps is not None:
        max_episode_steps = check_integer("max_episode_steps", max_episode_steps, 1,
                                          MAX_EPISODE_STEPS)
    torch.set_num_threads(1)
    model, agent, run = load_policy(path, trust_code=trust_code)
    result = evaluate_policy(model, agent, run, episodes=episodes, seed=seed, frontier=frontier,
                             max_episode_steps=max_episode_steps, greedy=greedy, map_file=map_file,
                             maps_dir=maps_dir, greedy_termination=greedy_termination,
                             deployment=deployment)
    write_json(Path(path) / "eval.json", result)
    return result


def evaluate_policy(
    model: torch.nn.Module,
    agent: Any,
    run: RunConfig,
    *,
    episodes: int = 5,
    seed: int = 10_000,
    frontier: bool = True,
    max_episode_steps: int | None = None,
    greedy: bool = True,
    map_file: str | None = None,
    maps_dir: str | None = None,
    greedy_termination: str | None = None,
    deployment: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Evaluate a loaded policy (:func:`load_policy`, :func:`oi.models.load_explorer`), as
    :func:`evaluate_run` does, without writing a file (arguments as there)."""
    episodes = check_integer("episodes", episodes, 1)
    seed = check_integer("seed", seed, 0, MAX_SEED)
    if max_episode_steps is not None:
        max_episode_steps = check_integer("max_episode_steps", max_episode_steps, 1,
                                          MAX_EPISODE_STEPS)
    torch.set_num_threads(1)
    if greedy_termination is not None:
        if not agent.uses_options:
            raise ConfigError("greedy_termination is a setting of Option-Interruption runs, not of AC")
        agent = dataclasses.replace(agent, greedy_termination=greedy_termination)
    cap = max_episode_steps if max_episode_steps is not None else run.max_episode_steps
    run = dataclasses.replace(run, max_episode_steps=cap)
    maps = check_eval_maps(run, map_file, maps_dir)  # every map read before the first episode
    rows: list[dict[str, Any]] = []
    frontier_rows: list[dict[str, Any]] = []
    for map_name in maps:
        here = _on_map(run, map_name)
        label = map_name if map_name is not None else (run.env_kwargs.get("maps") or run.map_name)
        for k in range(episodes):
            rows.append({"map": label, **policy_episode(model, agent, here, seed + k, greedy=greedy)})
        if frontier and run.env_id == EXPLORATION_ID:
            reference = env_factory(here)().unwrapped
            frontier_rows += [{"map": label, **frontier_episode(reference, seed + k)}
                              for k in range(episodes)]
    return {
        "agent": agent.agent,
        "policy": "greedy" if greedy else "sampled",
        "greedy_termination": getattr(agent, "greedy_termination", None),
        "maps": [m if m is not None else run.map_name for m in maps],
        "seed": seed,
        "max_episode_steps": cap,
        "episodes": rows,
        "summary": summarise_episodes(rows),
        "frontier": ({"episodes": frontier_rows, "summary": summarise_episodes(frontier_rows)}
                     if frontier_rows else None),
        "deployment": deployment,
    }


def learned_episode_on(path: str | Path, map_name: str | None, seed: int, *, greedy: bool = True,
                       greedy_termination: str | None = None, render: bool = False,
                       max_steps: int | None = None,
                       on_step: Callable[[Any], None] | None = None,
                       trust_code: bool = False) -> dict[str, Any]:
    """One episode of a trained run on a map of the user's choice (``oi explore --policy oi``,
    ``oi render exploration --policy oi``).

    Args:
        path: The run folder.
        map_name: A built-in name, ``house-SEED`` or a map file (None: the run's own maps).
        seed: The reset seed (and the policy's draws).
        greedy: Deploy greedily or sample.
        greedy_termination: Another greedy rule than the run's.
        render: Make the environment with ``render_mode="rgb_array"``.
        max_steps: Another step cap than the run's.
        on_step: See :func:`policy_episode`.
        trust_code: See :func:`load_policy`.
    """
    model, agent, run = load_policy(path, trust_code=trust_code)
    return learned_episode_with(model, agent, run, map_name, seed, greedy=greedy,
                                greedy_termination=greedy_termination, render=render,
                                max_steps=max_steps, on_step=on_step)


def learned_episode_with(model: torch.nn.Module, agent: Any, run: RunConfig, map_name: str | None,
                         seed: int, *, greedy: bool = True, greedy_termination: str | None = None,
                         render: bool = False, max_steps: int | None = None,
                         on_step: Callable[[Any], None] | None = None) -> dict[str, Any]:
    """One episode of a loaded policy (:func:`load_policy`, :func:`oi.models.load_explorer`) on a
    map of the user's choice; the arguments as :func:`learned_episode_on`'s."""
    if greedy_termination is not None:
        if not agent.uses_options:
            raise ConfigError("greedy_termination is a setting of Option-Interruption runs, not of AC")
        agent = dataclasses.replace(agent, greedy_termination=greedy_termination)
    here = _on_map(run, map_name)
    if max_steps is not None:
        here = dataclasses.replace(here, max_episode_steps=max_steps)
    if render:
        here = dataclasses.replace(here, env_kwargs={**here.env_kwargs, "render_mode": "rgb_array"})
    return policy_episode(model, agent, here, seed, greedy=greedy, on_step=on_step)
