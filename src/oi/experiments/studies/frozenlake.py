"""Slippery FrozenLake 8x8 with the options a user would write: is Option-Interruption held back
by its learning rates or by its options? (``oi reproduce frozenlake``, ``docs/frozenlake.md``.)

Two kinds of figures:

* **Ceilings**, exact: the best probability of reaching the goal within the step cap that any
  policy can have, by dynamic programming over the environment's own transition table
  (``env.unwrapped.P``): with every primitive action; with the actions the options offer in each
  state (an agent that may interrupt at every step can do no better); with the options run to
  their natural ends (no interruption); and with the one option that is a whole policy
  (``route_to_goal``) followed alone.
* **Learning**: tabular Option-Interruption with the user's options, with them and one one-step
  option per action (:func:`oi.experiments.studies.gym_tasks.frozen_lake`), and with the one-step options
  alone, at the scale-free defaults, at the ``fourrooms`` learning rates and with a ten times
  smaller meta-policy step (``lr_meta`` 0.1), and Actor-Critic on the primitive actions; each run is
  evaluated (greedy and sampled, on a separate environment, so training is not disturbed) after
  each of :data:`CHECKPOINTS` episodes of one run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from oi.agents.config import preset
from oi.experiments.stats import bootstrap_indices, mean_estimate
from oi.experiments.studies.gym_tasks import Task, frozen_lake
from oi.runners.ray_cluster import Backend
from oi.runners.spread import gather

#: Training episodes after which every run is evaluated (one run, evaluated on the way).
CHECKPOINTS = (3000, 10_000)
#: The agents' discount (the class defaults'), for the discounted-optimal ceiling.
GAMMA = 0.99
#: Reset seed of the first evaluation episode is ``EVAL_SEED + seed`` (as ``oi reproduce deployment``).
EVAL_SEED = 10_000


@dataclass(frozen=True)
class Variant:
    """One learner of the study.

    Attributes:
        name: Row label.
        method: ``"oi"`` or ``"ac"`` (:data:`oi.agents.config.METHODS`).
        primitives: Add one one-step option per action to the user's options.
        preset: Learning rates (:func:`oi.agents.config.preset`).
        user_options: Keep the user's options (False: the primitive ones alone).
        lr_meta: Another step size of the meta-policy (Eq. 6) than the preset's.
    """

    name: str
    method: str
    primitives: bool
    preset: str
    user_options: bool = True
    lr_meta: float | None = None


#: The learners compared.
VARIANTS = (
    Variant("OI, user options", "oi", False, "default"),
    Variant("OI, user options, fourrooms rates", "oi", False, "fourrooms"),
    Variant("OI, user + primitive options", "oi", True, "default"),
    Variant("OI, user + primitive options, fourrooms rates", "oi", True, "fourrooms"),
    Variant("OI, primitive options only", "oi", True, "default", user_options=False),
    Variant("OI, primitive options only, fourrooms rates", "oi", True, "fourrooms", user_options=False),
    Variant("OI, user options, lr_meta 0.1", "oi", False, "default", lr_meta=0.1),
    Variant("OI, user + primitive options, lr_meta 0.1", "oi", True, "default", lr_meta=0.1),
    Variant("OI, primitive options only, lr_meta 0.1", "oi", True, "default", user_options=False,
            lr_meta=0.1),
    Variant("AC (primitive actions)", "ac", False, "default"),
)


def transitions(task: Task) -> np.ndarray:
    """``float[S, A, S]``: the environment's transition probabilities (its ``P`` table)."""
    env = task.make_env()
    table = env.unwrapped.P  # type: ignore[attr-defined]
    env.close()
    P = np.zeros((task.n_states, task.n_actions, task.n_states))
    for s, by_action in table.items():
        for a, outcomes in by_action.items():
            for p, s2, _, _ in outcomes:
                P[s, a, s2] += p
    return P


def _goal_terminal(task: Task) -> tuple[np.ndarray, np.ndarray]:
    """``reward[S]`` (1 at the goal) and ``terminal[S]``."""
    terminal = np.zeros(task.n_states, dtype=bool)
    terminal[list(task.terminal_states)] = True
    goal = np.zeros(task.n_states)
    goal[task.n_states - 1] = 1.0  # FrozenLake's goal is the last cell
    return goal, terminal


def best_success(P: np.ndarray, allowed: np.ndarray, goal: np.ndarray, terminal: np.ndarray,
                 horizon: int) -> np.ndarray:
    """``float[S]``: the largest probability of reaching the goal within ``horizon`` steps when
    the action in state ``s`` must be one with ``allowed[s, a]`` (finite-horizon value iteration)."""
    V = np.zeros(P.shape[0])
    for _ in range(horizon):
        after = np.where(terminal, goal, V)  # a terminal cell ends the episode: 1 at the goal
        Q = np.where(allowed, P @ after, -np.inf)
        V = np.where(terminal, 0.0, np.max(Q, axis=1, initial=0.0))
    return V


def discounted_greedy(P: np.ndarray, allowed: np.ndarray, goal: np.ndarray, terminal: np.ndarray,
                      gamma: float, sweeps: int = 5000) -> np.ndarray:
    """``bool[S, A]``: the one allowed action per state of the policy that is optimal for the
    discounted return (γ, as the agents learn it), by value iteration."""
    V = np.zeros(P.shape[0])
    Q = np.zeros(allowed.shape)
    for _ in range(sweeps):
        Q = np.where(allowed, P @ np.where(terminal, goal, gamma * V), -np.inf)
        V = np.where(terminal, 0.0, np.max(Q, axis=1, initial=0.0))
    chosen = np.zeros_like(allowed)
    chosen[np.arange(P.shape[0]), np.argmax(Q, axis=1)] = True
    return chosen


def options_to_their_end(P: np.ndarray, task: Task, goal: np.ndarray, terminal: np.ndarray,
                         horizon: int) -> np.ndarray:
    """``float[S]``: the best success within ``horizon`` steps choosing among the available
    options only where the running one has reached its natural end (No-Interruption)."""
    t = task.tables()
    if np.any(t.max_steps > 1):  # type: ignore[operator]
        raise ValueError("options bounded to more than one step need their step count in the state")
    n_options, n_states = t.available.shape
    rows = np.arange(n_states)
    ends = t.finished | (t.max_steps[:, None] == 1)  # type: ignore[index]
    V = np.zeros(n_states)
    W = np.zeros((n_options, n_states))  # the option running at s, about to act
    for _ in range(horizon):
        W_next = np.zeros_like(W)
        for o in range(n_options):
            acts = t.action[o] >= 0
            cont = np.where(terminal, goal, np.where(ends[o], V, W[o]))
            step = P[rows, np.maximum(t.action[o], 0)] @ cont
            W_next[o] = np.where(acts & ~terminal, step, 0.0)
        W = W_next
        V = np.where(terminal, 0.0, np.max(np.where(t.available, W, 0.0), axis=0))
    return V


def ceilings(task: Task, start: int = 0) -> dict[str, float]:
    """The exact ceilings of the study from ``start`` (see the module's docstring)."""
    P = transitions(task)
    goal, terminal = _goal_terminal(task)
    t = task.tables()
    offered = np.zeros((task.n_states, task.n_actions), dtype=bool)
    for o in range(t.n_options):
        states = np.flatnonzero(t.available[o])
        offered[states, t.action[o, states]] = True
    route = np.zeros_like(offered)
    states = np.flatnonzero(t.available[0])
    route[states, t.action[0, states]] = True
    every = np.ones_like(offered)
    cap = task.max_episode_steps
    gamma_optimal = discounted_greedy(P, every, goal, terminal, GAMMA)
    return {
        "every_action": float(best_success(P, every, goal, terminal, cap)[start]),
        "every_action_gamma_optimal": float(best_success(P, gamma_optimal, goal, terminal, cap)[start]),
        "options_interrupted_at_every_step": float(best_success(P, offered, goal, terminal, cap)[start]),
        "options_to_their_end": float(options_to_their_end(P, task, goal, terminal, cap)[start]),
        f"{t.names[0]}_alone": float(best_success(P, route, goal, terminal, cap)[start]),
    }


def _agent(variant: Variant, task: Task, seed: int) -> Any:
    from oi.agents.tabular import ActorCriticAgent, OptionInterruptionAgent

    overrides = {} if variant.lr_meta is None else {"lr_meta": variant.lr_meta}
    config = preset(variant.method, variant.preset, **overrides)
    if variant.method == "ac":
        return ActorCriticAgent(task.n_states, task.n_actions, config, seed=seed)  # type: ignore[arg-type]
    return OptionInterruptionAgent(task.tables(), task.n_actions, config, seed=seed)  # type: ignore[arg-type]


def variant_run(variant: Variant, seed: int, checkpoints: Sequence[int] = CHECKPOINTS,
                eval_episodes: int = 1000) -> dict[str, Any]:
    """Train one agent of ``variant`` and evaluate it after each of ``checkpoints`` episodes.

    Returns:
        ``{"variant", "seed", "after": {episodes: {"greedy": success, "sampled": success,
        "train_last500": success}}}``; success is the share of episodes reaching the goal.
    """
    from oi.runners.sequential import evaluate, train

    task = frozen_lake(primitives=variant.primitives, user_options=variant.user_options)
    env, probe = task.make_env(), task.make_env()
    agent = _agent(variant, task, seed)
    after: dict[str, dict[str, float]] = {}
    done = 0
    for k, total in enumerate(sorted(checkpoints)):
        stats = train(env, agent, total - done, seed=seed if k == 0 else None)
        done = total
        after[str(total)] = {
            "train_last500": float(stats.returns[-500:].mean()),
            **{policy: float(evaluate(probe, agent, eval_episodes, seed=EVAL_SEED + seed,
                                      policy=policy).returns.mean())
               for policy in ("greedy", "sampled")},
        }
    return {"variant": variant.name, "seed": int(seed), "after": after}


def _one(job: tuple[int, int, tuple[int, ...], int]) -> dict[str, Any]:
    index, seed, checkpoints, eval_episodes = job
    return variant_run(VARIANTS[index], seed, checkpoints, eval_episodes)


def reproduce_frozenlake(seeds: Sequence[int], checkpoints: Sequence[int] = CHECKPOINTS,
                         eval_episodes: int = 1000, jobs: int = 1, progress: bool = True,
                         backend: Backend | None = None) -> dict[str, Any]:
    """Every variant and seed (spread over ``jobs`` local processes or Ray tasks,
    :func:`oi.runners.spread.spread`; None: the current backend), the ceilings, and a summary:
    per variant and checkpoint the mean success over seeds with a 95% bootstrap interval. Rows
    are in the order (variant, seed) whatever the backend, so the same seeds give the same file."""

    work = [(i, int(s), tuple(checkpoints), eval_episodes) for i in range(len(VARIANTS)) for s in seeds]
    rows = gather(_one, work, jobs=jobs, backend=backend, desc="variant x seed", progress=progress)
    return {
        "seeds": [int(s) for s in seeds],
        "checkpoints": [int(c) for c in sorted(checkpoints)],
        "eval_episodes": eval_episodes,
        "ceilings": {"user options": ceilings(frozen_lake()),
                     "user + primitive options": ceilings(frozen_lake(primitives=True))},
        "summary": summarise(rows),
        "variants": [dataclasses.asdict(v) for v in VARIANTS],
        "runs": rows,
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, dict[str, float]]]]:
    """Per variant, checkpoint and policy: mean success over seeds with a 95% bootstrap interval
    (resampling seeds; fixed resampling seed, so the same rows give the same intervals)."""
    out: dict[str, dict[str, dict[str, dict[str, float]]]] = {}
    for name in dict.fromkeys(r["variant"] for r in rows):
        mine = [r for r in rows if r["variant"] == name]
        indices = bootstrap_indices(len(mine), 10_000, np.random.default_rng(0))
        out[name] = {
            episodes: {
                policy: mean_estimate(np.array([r["after"][episodes][policy] for r in mine]),
                                      indices).as_dict(3)
                for policy in ("greedy", "sampled")
            }
            for episodes in mine[0]["after"]
        }
    return out


def format_table(doc: dict[str, Any]) -> str:
    """The study as Markdown: the ceilings, then success per learner (mean [95% CI] over seeds)."""
    c_user, c_prim = doc["ceilings"]["user options"], doc["ceilings"]["user + primitive options"]
    lines = [
        "| best possible success within the 200-step cap (exact) | user options | user + primitive options |",
        "|---|---|---|",
    ]
    labels = {"every_action": "any policy over the 4 actions",
              "every_action_gamma_optimal": "the policy optimal for the discounted return (γ 0.99)",
              "options_interrupted_at_every_step": "options, interrupted at every step (OI's ceiling)",
              "options_to_their_end": "options run to their natural end (No-Interruption's)",
              "route_to_goal_alone": "the `route_to_goal` option alone"}
    for key, label in labels.items():
        lines.append(f"| {label} | {c_user[key]:.3f} | {c_prim[key]:.3f} |")
    checkpoints = [str(c) for c in doc["checkpoints"]]
    head = " | ".join(f"{policy} after {int(c):,}" for c in checkpoints for policy in ("greedy", "sampled"))
    lines += ["", f"| learner ({len(doc['seeds'])} seeds) | {head} |",
              "|---|" + "---|" * (2 * len(checkpoints))]
    for name, table in doc["summary"].items():
        cells = " | ".join(
            f"{table[c][p]['mean']:.3f} [{table[c][p]['ci95_low']:.3f}, {table[c][p]['ci95_high']:.3f}]"
            for c in checkpoints for p in ("greedy", "sampled"))
        lines.append(f"| {name} | {cells} |")
    return "\n".join(lines) + "\n"
