"""Labelled episodes for imitation: the teacher's own, and the learner's own (DAgger).

One episode on a new generated training house, through the same options and observation the
learner is trained and deployed with (:class:`oi.options.OptionsWrapper` over the run's options,
the run's environment). Who acts:

* the teacher alone (``model=None``, DAgger's iteration 0): at each decision it starts its
  cheapest option; along a route, at a share ``mid_route_rate`` of the states, it asks what
  continuing costs and interrupts where a start is shorter by more than ``switch_margin``;
* the learner (DAgger's later iterations): the network acts as deployed (greedy, the agent's
  own greedy rule, or sampled); the teacher labels the learner's own states: every decision
  (where no option runs, and where the learner interrupts) and a share ``mid_route_rate`` of
  the states along routes. With ``teacher_share`` > 0 the teacher's answer is followed at a
  labelled state with that probability (DAgger's β-mixture).

Every draw of an episode (its house and start, the states sampled along routes, the mixture,
the learner's own sampling) comes from its one seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import DeepOptionInterruptionConfig, RunConfig
from oi.explorers.episode import run_episode
from oi.explorers.teacher import CONTINUATION_RULE, TeacherLabel, TeacherLike
from oi.explorers.utility import UtilityExplorer
from oi.options import OptionsWrapper
from oi.options.library import resolve_options
from oi.options.library.planners import PlannerOption
from oi.planning.targets import Route, SelectionRule
from oi.runners.envs import env_factory


@dataclass(frozen=True)
class CollectSettings:
    """How an episode is labelled.

    Attributes:
        mid_route_rate: Share of the states along a route that are labelled.
        switch_margin: Steps a start must save over continuing for the teacher to interrupt.
        teacher_share: Where the learner acts: probability that the teacher's answer is followed
            at a labelled state (DAgger's β; 0: the learner's own choices throughout).
        greedy: The learner acts greedily (as deployed) or samples its policy.
        gamma: Discount of ``return_to_go``.
    """

    mid_route_rate: float = 0.25
    switch_margin: float = 2.0
    teacher_share: float = 0.0
    greedy: bool = True
    gamma: float = 0.99


def episode_seed(master: int, iteration: int, episode: int) -> int:
    """The reset seed (house and start) of episode ``episode`` of DAgger iteration ``iteration``;
    every other draw of the episode is seeded from it too."""
    seq = np.random.SeedSequence([master, iteration, episode, 0xDA])
    return int(seq.generate_state(1)[0])


def running_route(wrapper: OptionsWrapper) -> Route | None:
    """The route of the planner option running in ``wrapper`` (None: none runs, or it is not a
    planner option)."""
    index = wrapper.running_option
    if index < 0:
        return None
    owner = getattr(wrapper.options[index].policy, "__self__", None)
    return owner.route if isinstance(owner, PlannerOption) else None


def _teacher_move(label: TeacherLabel, running: int, margin: float) -> tuple[int, bool]:
    """What the teacher does at a labelled state: ``(option, start)``."""
    choice = label.choice
    if running >= 0:
        if choice is not None and label.switch(margin):
            return choice, True
        return running, False
    return (choice if choice is not None else 0), True


def collect_episode(run: RunConfig, teacher: TeacherLike, seed: int, settings: CollectSettings, *,
                    model: torch.nn.Module | None = None,
                    agent: DeepOptionInterruptionConfig | None = None
                    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """One labelled episode (see the module docstring).

    Args:
        run: The run whose environment and options the learner uses (``env_kwargs``:
            ``maps="generated"`` and the observation; ``options``: ``targets-K``).
        teacher: Labels the states (its ``k`` candidates are the options ``0 .. k - 1``).
        seed: The episode's seed (:func:`episode_seed`).
        settings: How states are labelled.
        model, agent: The learner (None: the teacher acts).

    Returns:
        ``(rows, episode)``: the arrays of :data:`oi.runners.imitation_data.ROW_FIELDS` and the
        figures of :data:`oi.runners.imitation_data.EPISODE_FIELDS`.
    """
    env = env_factory(run)()
    wrapper = OptionsWrapper(env, resolve_options(run.options))
    base: Any = env.unwrapped
    n = len(wrapper.options)
    k = min(teacher.k, n)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x1A]))
    actor = None
    if model is not None:
        assert agent is not None
        actor = Actor(agent, 1, torch.Generator().manual_seed(seed), greedy=settings.greedy)
    obs, info = wrapper.reset(seed=seed)
    rows: dict[str, list[Any]] = {name: [] for name in (
        "observation", "features", "available", "running", "costs", "exact", "continue_cost", "kind",
        "step")}
    rewards: list[float] = []
    figures = {"labels": 0, "label_seconds": 0.0, "simulated_steps": 0, "teacher_followed": 0,
               "interruptions": 0, "departures": 0}
    step = 0
    while True:
        available = np.asarray(info["option_available"], dtype=bool)
        features = np.asarray(info["option_features"], dtype=np.float32)
        running = wrapper.running_option
        option, start = running, False
        proposed_start = running < 0
        if actor is not None and model is not None:
            with torch.no_grad():
                out = model(torch.from_numpy(obs[None]), torch.from_numpy(features[None]))
            choice = actor.act(out, available[None], np.array([running < 0]), obs[None])
            option, start = int(choice.choice[0]), bool(choice.option_start[0])
            proposed_start = start
        interrupted = running >= 0 and proposed_start
        route = running_route(wrapper) if running >= 0 else None
        along = (running >= 0 and not interrupted and route is not None
                 and rng.random() < settings.mid_route_rate)
        if (running < 0 or interrupted or along) and available[:k].any():
            label = teacher.label(base, base.frontier_planner, route)
            figures["labels"] += 1
            figures["label_seconds"] += label.seconds
            figures["simulated_steps"] += label.simulated_steps
            costs = np.full(n, np.inf, dtype=np.float32)
            exact = np.ones(n, dtype=bool)
            costs[:k], exact[:k] = label.costs[:k], label.exact[:k]
            costs[~available] = np.inf
            rows["observation"].append(obs.copy())
            rows["features"].append(features)
            rows["available"].append(available)
            rows["running"].append(running)
            rows["costs"].append(costs)
            rows["exact"].append(exact)
            rows["continue_cost"].append(label.continue_cost if route is not None else math.nan)
            rows["kind"].append(0 if running < 0 else (2 if interrupted else 1))
            rows["step"].append(step)
            follow = actor is None or rng.random() < settings.teacher_share
            if follow:
                option, start = _teacher_move(label, running if route is not None else -1,
                                              settings.switch_margin)
                figures["teacher_followed"] += 1
                if actor is not None:
                    actor.option[0] = option
            if start and label.choice is not None and option != 0 and option < k:
                figures["departures"] += 1
        elif actor is None and running < 0:  # nothing labelled to start: the first available (a move)
            option, start = int(np.flatnonzero(available)[0]), True
        if interrupted and start:
            figures["interruptions"] += 1
        obs, reward, terminated, truncated, info = wrapper.step((option, start))
        rewards.append(float(reward))
        step += 1
        if terminated or truncated:
            break
    env.close()
    classic = _classic_steps(run, seed, getattr(teacher, "rule", CONTINUATION_RULE))
    out_rows = _packed_rows(rows, rewards, settings.gamma, wrapper)
    episode: dict[str, Any] = {"seed": seed, "steps": step, "success": bool(info.get("success", terminated)),
               "path_length": float(info.get("path_length", math.nan)), "classic_steps": classic,
               **figures}
    return out_rows, episode


def _packed_rows(rows: dict[str, list[Any]], rewards: list[float], gamma: float,
                 wrapper: OptionsWrapper) -> dict[str, np.ndarray]:
    """The labelled rows of one episode as arrays, with each row's discounted return to go and
    steps to go (from the episode's ``rewards``)."""
    step = len(rewards)
    returns = np.zeros(step, dtype=np.float64)
    running_return = 0.0
    for t in range(step - 1, -1, -1):
        running_return = rewards[t] + gamma * running_return
        returns[t] = running_return
    steps_at = np.asarray(rows["step"], dtype=np.int32)
    shape = wrapper.observation_space.shape
    n, d = len(wrapper.options), wrapper.options.n_features
    return {
        "observation": np.asarray(rows["observation"], dtype=np.uint8).reshape(-1, *tuple(shape or ())),
        "features": np.asarray(rows["features"], dtype=np.float32).reshape(-1, n, d),
        "available": np.asarray(rows["available"], dtype=bool).reshape(-1, n),
        "running": np.asarray(rows["running"], dtype=np.int16),
        "costs": np.asarray(rows["costs"], dtype=np.float32).reshape(-1, n),
        "exact": np.asarray(rows["exact"], dtype=bool).reshape(-1, n),
        "continue_cost": np.asarray(rows["continue_cost"], dtype=np.float32),
        "kind": np.asarray(rows["kind"], dtype=np.uint8),
        "step": steps_at,
        "return_to_go": returns[steps_at].astype(np.float32) if step else np.zeros(0, np.float32),
        "steps_to_go": (step - steps_at).astype(np.int32),
    }


def _classic_steps(run: RunConfig, seed: int, rule: SelectionRule = CONTINUATION_RULE) -> int:
    """Steps of the classic explorer ``rule`` (the teacher's ranking and continuation) from the
    same house and start (-1: it did not reach the threshold), for a paired figure on the
    training houses."""
    env = env_factory(run)()
    result = run_episode(env, UtilityExplorer(env, rule), seed=seed)
    env.close()
    return int(result.steps) if result.success else -1
