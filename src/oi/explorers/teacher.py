"""The teacher of the learned explorer: what each first choice costs, found by simulation.

At a moment of an exploration episode the teacher answers one question for each of the ``k``
best frontier targets by the best classic rule (the targets of the options ``target_1`` ..
``target_k``, :func:`oi.options.library.planners.target_options`): how many steps the rest of
the episode takes to the coverage threshold if the robot heads for that target now and then
explores by the best classic rule (:data:`CONTINUATION_RULE`, the ``frontier-gain``
explorer). Where a route is being followed, it also answers what *continuing* that route to
its natural end, then the classic rule, costs: an interruption is worth it where some start is
shorter than that. The environment is deterministic, so each answer is exact: it is simulated
by the compiled rollout of the classic rule (:func:`oi.explorers.rollout.rest_of_episode`, on
copies of the environment's arrays), or with ``compiled=False`` step by step on the environment
itself (:meth:`oi.envs.exploration.env.ExplorationEnv.snapshot` and ``restore``), the reference
the compiled path is tested against: the same answers; nothing of a simulation is seen from
outside.

Simulations are bounded by the best so far plus ``slack`` steps: one that cannot come within
``slack`` of the best is stopped, and its cost is then a lower bound (``exact`` false). With
``slack`` 0 this is the lookahead planner's pruning (:mod:`oi.explorers.lookahead`); a few
steps of slack keep every cost near the best exact, which soft imitation targets and a
learned option-value critic need.

**Moments already simulated** (``memo``). From a moment where the classic rule chooses a new
target, the rest of its episode depends on that moment alone (the known map, the trail, the
pose and the targets already reached; the environment and the rule are deterministic). So every
such moment a finished simulation passed through is remembered with the steps it still took,
and a later simulation that reaches the same moment stops there with the remembered rest:
exact, not a bound. Consecutive answers mostly share their classic continuation (the rest after
the best start now is what the previous answer simulated after its choice), so the best start
and the continuation of a running route usually cost a few steps. The table is kept for one
episode.

The interface is narrow on purpose (another teacher can replace this one): a
:class:`Teacher` has ``k`` and ``label(env, planner, running) -> TeacherLabel``.
:class:`TeacherExplorer` is the teacher acting on its own answers, the reference a learner
that imitates it is measured against.

The continuation and the ranking follow :data:`CONTINUATION_RULE`, which *is*
:data:`oi.planning.targets.BEST_CLASSIC_RULE`: a new best classic rule there changes the
teacher, the target options and ``frontier-gain`` together.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import exploration_env
from oi.explorers.rollout import RolloutStart, rest_of_episode
from oi.explorers.utility import UtilityExplorer
from oi.planning.targets import BEST_CLASSIC_RULE, FrontierPlanner, Route, SelectionRule, plan_route
from oi.planning.view import RobotView

#: The rule that ranks the candidates and that every simulation follows after its first choice:
#: the best classic rule (the one constant every learned result is compared with).
CONTINUATION_RULE: SelectionRule = BEST_CLASSIC_RULE


@dataclass(frozen=True)
class TeacherLabel:
    """The teacher's answer at one moment.

    Attributes:
        costs: ``float64[k]``: steps to the coverage threshold after heading for the
            ``i + 1``-th best target now, then the classic rule (inf: no such target, or the
            episode could not reach the threshold that way).
        exact: ``bool[k]``: the cost is exact (false: its simulation was stopped at the
            bound, the true cost is at least ``costs[i]``).
        continue_cost: Steps to the threshold when the running route is followed to its
            natural end, then the classic rule (NaN: no route runs).
        continue_exact: ``continue_cost`` is exact.
        targets: ``(row, col, gain_pixels)`` of each candidate, best first.
        simulated_steps: Environment steps simulated for this answer.
        seconds: Wall time of this answer.
    """

    costs: np.ndarray
    exact: np.ndarray
    continue_cost: float
    continue_exact: bool
    targets: tuple[tuple[int, int, int], ...]
    simulated_steps: int
    seconds: float

    @property
    def best(self) -> float:
        """The cheapest start (inf where none reaches the threshold)."""
        return float(self.costs.min()) if self.costs.size else math.inf

    @property
    def choice(self) -> int | None:
        """The index of the cheapest start (ties: the better-ranked), None where no start
        reaches the threshold."""
        if not self.costs.size or not np.isfinite(self.costs).any():
            return None
        return int(np.argmin(self.costs))

    def switch(self, margin: float) -> bool:
        """Whether the running route should be interrupted: the cheapest start is shorter than
        continuing by more than ``margin`` steps (False where nothing runs)."""
        if math.isnan(self.continue_cost) or self.choice is None:
            return False
        return self.best < self.continue_cost - margin


class TeacherLike(Protocol):
    """What a teacher offers the imitation learner (this module's :class:`Teacher` or a faster
    one)."""

    k: int

    def label(self, env: Any, planner: FrontierPlanner, running: Route | None = None) -> TeacherLabel:
        """The costs of the ``k`` starts (and of continuing ``running``) at ``env``'s moment."""
        ...


def fresh_planner(planner: FrontierPlanner) -> FrontierPlanner:
    """A new planner that computes the same targets as ``planner`` (its settings, no state)."""
    settings = getattr(planner, "settings", None)
    if callable(settings):
        return FrontierPlanner(**settings())
    return FrontierPlanner(cluster_length_m=planner.cluster_length_m, goal_radius_m=planner.goal_radius_m,
                           min_gain_pixels=planner.min_gain_pixels)


class Teacher:
    """Costs of the ``k`` best first choices (and of continuing), by bounded simulation.

    Args:
        k: Candidates: the ``k`` best targets by :data:`CONTINUATION_RULE`.
        slack: Steps a simulation may run beyond the best so far before it is stopped.
        rule: The ranking and continuation rule (default :data:`CONTINUATION_RULE`).
        memo: Remember the moments simulated this episode (see the module docstring; the same
            answers, found faster).
        compiled: Simulate by the compiled rollout (default); False: step by step on the
            environment, the reference (the same answers, about three times slower).

    Attributes:
        labels: Answers given; ``simulated_steps``: environment steps simulated in all;
        ``memo_hits``: simulations that ended at a remembered moment.
    """

    def __init__(self, k: int = 4, *, slack: float = 10.0, rule: SelectionRule | None = None,
                 memo: bool = True, compiled: bool = True) -> None:
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            raise ConfigError(f"the teacher's k must be an integer >= 1, got {k!r}")
        if not (isinstance(slack, (int, float)) and not isinstance(slack, bool) and slack >= 0
                and math.isfinite(slack)):
            raise ConfigError(f"the teacher's slack must be a finite number >= 0, got {slack!r}")
        self.k = k
        self.slack = float(slack)
        self.rule = rule if rule is not None else CONTINUATION_RULE
        self.labels = 0
        self.simulated_steps = 0
        self.memo_hits = 0
        self.use_memo = bool(memo)
        self.compiled = bool(compiled)
        #: Moment -> steps still taken from there (the compiled rollouts' keys, or the Python
        #: simulation's digests, :func:`moment_key`), for one episode.
        self.memo: dict[Any, int] = {}
        self._memo_episode: tuple[int, int] | None = None

    def candidates(self, view: RobotView, planner: FrontierPlanner) -> tuple[tuple[int, int, int], ...]:
        """``(row, col, gain_pixels)`` of the ``k`` best targets of ``view``'s moment, best first
        (the targets of ``target_1`` .. ``target_k``)."""
        targets = planner.targets(view, self.rule.candidates)
        order = planner.order(view, self.rule)[: self.k]
        return tuple((int(targets.cells[i, 0]), int(targets.cells[i, 1]), int(targets.gain_pixels[i]))
                     for i in order.tolist())

    def label(self, env: gym.Env[Any, Any] | ExplorationEnv, planner: FrontierPlanner,
              running: Route | None = None) -> TeacherLabel:
        """The teacher's answer at ``env``'s current moment.

        Args:
            env: The exploration environment, at the moment to label; it is stepped for the
                simulations and restored after each.
            planner: The planner whose targets (and reached targets) define the candidates: the
                environment's ``frontier_planner`` for its target options, an explorer's own
                planner for that explorer.
            running: The route being followed, if any (its continuation is simulated too; it is
                not changed).
        """
        began = time.perf_counter()
        base = exploration_env(env, "the teacher")
        episode = (id(base.world), base.episode_index)
        if episode != self._memo_episode:
            self.memo.clear()
            self._memo_episode = episode
        view = planner.prepare(base.option_state().view())
        picks = self.candidates(view, planner)
        rest = self._compiled_rest(base, planner, view) if self.compiled else \
            self._python_rest(base, planner, view)
        simulated = 0
        best = math.inf
        continue_cost, continue_exact = math.nan, False
        if running is not None:
            continue_cost, continue_exact, n = rest(running, best)
            simulated += n
            best = min(best, continue_cost)
        costs = np.full(self.k, np.inf)
        exact = np.ones(self.k, dtype=bool)
        for i, (row, col, gain) in enumerate(picks):
            route = plan_route(view, (row, col), gain)
            if route is None:  # pragma: no cover - the targets are reachable by construction
                continue
            costs[i], exact[i], n = rest(route, best + self.slack)
            simulated += n
            best = min(best, costs[i])
        self.labels += 1
        self.simulated_steps += simulated
        return TeacherLabel(costs, exact, continue_cost, continue_exact, picks, simulated,
                            time.perf_counter() - began)

    def _compiled_rest(self, base: ExplorationEnv, planner: FrontierPlanner,
                       view: RobotView) -> Callable[[Route, float], tuple[float, bool, int]]:
        """The rest after a first route, by the compiled rollout
        (:func:`oi.explorers.rollout.rest_of_episode`: the same steps as :meth:`_simulate`, on
        copies, so the environment is not touched)."""
        start = RolloutStart(base, planner, self.rule, view)
        memo = self.memo if self.use_memo else None

        def rest(route: Route, bound: float) -> tuple[float, bool, int]:
            out = rest_of_episode(start, route, bound, memo)
            self.memo_hits += int(out.remembered)
            return out.cost, out.exact, out.steps
        return rest

    def _python_rest(self, base: ExplorationEnv, planner: FrontierPlanner,
                     view: RobotView) -> Callable[[Route, float], tuple[float, bool, int]]:
        """The rest after a first route, simulated step by step on the environment itself
        (snapshot, then restore after each): the reference the compiled path is tested against."""
        reached = planner.reached
        snapshot = base.snapshot()

        def rest(route: Route, bound: float) -> tuple[float, bool, int]:
            try:
                return self._simulate(base, planner, view, replace(route), reached, bound)
            finally:
                base.restore(snapshot)
        return rest

    def _simulate(self, env: ExplorationEnv, planner: FrontierPlanner, view: RobotView, route: Route,
                  reached: frozenset[tuple[int, int]], bound: float) -> tuple[float, bool, int]:
        """``(cost, exact, steps simulated)`` of following ``route``, then the classic rule, from
        the current moment (stopped at ``bound`` steps: then ``(bound, False)``)."""
        own = fresh_planner(planner)
        start = own.prepare(view)
        for cell in reached:
            own.note_reached(start, cell)
        follower = _Follower(env, self.rule, own, self.memo if self.use_memo else None)
        follower.follow(route)
        steps = 0
        while steps < bound:
            follower.steps = steps
            action = follower.act(None, {})
            if follower.remaining is not None:
                self.memo_hits += 1
                return self._finished(follower, steps + follower.remaining), True, steps
            if follower.done:
                return math.inf, True, steps
            _, _, terminated, truncated, _ = env.step(action)
            steps += 1
            if terminated:
                return self._finished(follower, steps), True, steps
            if truncated:
                return math.inf, True, steps
        return float(bound), False, steps

    def _finished(self, follower: _Follower, cost: int) -> float:
        """Remember the rest of the episode from each moment ``follower`` chose at."""
        if self.use_memo:
            for key, at in follower.visits:
                self.memo[key] = cost - at
        return float(cost)


def moment_key(env: ExplorationEnv, reached: frozenset[tuple[int, int]]) -> bytes:
    """What the classic rule's rest of the episode depends on at a moment where it chooses: the
    known map, the trail, the pose and the targets already reached (a digest)."""
    digest = hashlib.blake2b(digest_size=20)
    digest.update(np.ascontiguousarray(env.known_map).tobytes())
    digest.update(np.packbits(env.trail).tobytes())
    digest.update(np.array([*env.robot_cell, env.heading, *sorted(c for cell in reached for c in cell)],
                           dtype=np.int64).tobytes())
    return digest.digest()


class _Follower(UtilityExplorer):
    """The classic rule inside a simulation: it notes the moments it chooses at, and stops at
    one already remembered (``remaining``: the steps still taken from there)."""

    def __init__(self, env: ExplorationEnv, rule: SelectionRule, planner: FrontierPlanner,
                 memo: dict[bytes, int] | None) -> None:
        super().__init__(env, rule, planner)
        self.memo = memo
        self.steps = 0
        self.visits: list[tuple[bytes, int]] = []
        self.remaining: int | None = None

    def choose(self, view: RobotView) -> Route | None:
        """The classic choice, unless this moment is remembered (then None, and ``remaining``)."""
        if self.memo is not None:
            key = moment_key(self.env, self.planner.reached)
            known = self.memo.get(key)
            if known is not None and self.env.elapsed_steps + known <= self.env.max_steps:
                self.remaining = known
                return None
            self.visits.append((key, self.steps))
        return super().choose(view)



class TeacherExplorer(UtilityExplorer):
    """The teacher acting on its own answers: an explorer (policy ``teacher`` of the imitation
    experiment), the reference a learner that imitates it is measured against.

    At each decision (a route ended, or none yet) it heads for the cheapest of its ``k`` starts
    (:meth:`Teacher.label`); while a route runs, at a share ``mid_route_rate`` of the states
    (drawn from its own generator, seeded) it also asks what continuing costs and switches to
    the cheapest start where that is shorter by more than ``margin`` steps. With
    ``mid_route_rate`` 0 and ``k`` 4 it makes the lookahead planner's choices.

    Args:
        env: The exploration environment (wrapped or not).
        teacher: The teacher (default: :class:`Teacher` with ``k`` 4).
        margin: Steps a switch must save.
        mid_route_rate: Share of the states along a route at which switching is considered.
        seed: Seed of the draws that pick those states.

    Attributes:
        switches: Routes interrupted this episode; ``labels``: answers asked this episode.
    """

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, teacher: TeacherLike | None = None, *,
                 margin: float = 2.0, mid_route_rate: float = 0.0, seed: int = 0) -> None:
        teacher = teacher if teacher is not None else Teacher(4)
        # its own routes end, and its candidates are drawn, as the teacher's rule says
        super().__init__(env, getattr(teacher, "rule", CONTINUATION_RULE))
        if not (isinstance(mid_route_rate, (int, float)) and 0 <= mid_route_rate <= 1):
            raise ConfigError(f"mid_route_rate must lie in [0, 1], got {mid_route_rate!r}")
        self.teacher: TeacherLike = teacher
        self.margin = float(margin)
        self.mid_route_rate = float(mid_route_rate)
        self.rng = np.random.default_rng(seed)
        self.switches = 0
        self.labels = 0

    def reset(self) -> None:
        """Forget the route and the counts (called on its own when a new episode starts)."""
        super().reset()
        self.switches = 0
        self.labels = 0

    def act(self, observation: Any, info: dict[str, Any]) -> int:
        """The next move; see the class docstring."""
        if self._episode != self.env.episode_index:
            self.reset()
        if self.route is not None and self.mid_route_rate > 0 and self.rng.random() < self.mid_route_rate:
            view = self.planner.prepare(self.env.option_state().view())
            if not self.route_ended(view):
                label = self.teacher.label(self.env, self.planner, self.route)
                self.labels += 1
                if label.switch(self.margin):
                    self.route = self._route_to(view, label)
                    self.switches += 1
                    self.decisions += 1
        return super().act(observation, info)

    __call__ = act

    def choose(self, view: RobotView) -> Route | None:
        """The route to the cheapest start, or None when no target is left."""
        if not len(self.planner.targets(view, self.rule.candidates)):
            return None
        label = self.teacher.label(self.env, self.planner, None)
        self.labels += 1
        self.decisions += 1
        return self._route_to(view, label)

    def _route_to(self, view: RobotView, label: TeacherLabel) -> Route | None:
        choice = label.choice if label.choice is not None else 0
        row, col, gain = label.targets[choice]
        return plan_route(view, (row, col), gain)
