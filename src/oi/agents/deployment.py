"""Greedy deployment: the one rule that decides whether a running option terminates
(:func:`deployed_termination`, with its threshold :data:`GREEDY_THRESHOLD`), used by the tabular
and the deep agents, and what a deployed agent remembers within an episode so that greedy
execution cannot loop.

A greedy policy over options is deterministic: if it comes back to a state where it made a
choice, it makes the same choice again, and a cycle of such choices repeats until the step cap.
:class:`ChoiceMemory` counts, per state, the options started there in this episode; the
``loop_free`` deployment mode (:class:`oi.agents.config.InterruptionSettings`) starts, among the
available options, only those started least often in this state so far, the most preferred of
them. A first visit is plain greedy; each revisit of a state turns to the next option, like a
rotor-router walk, which in a finite deterministic world cannot repeat one cycle forever. The
state is whatever identifies the agent's input: the ``Discrete`` observation of a tabular agent,
the bytes of a deep agent's image.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np


def state_key(observation: Any) -> bytes:
    """A compact key of an observation (an int, or an array's bytes)."""
    if isinstance(observation, (int, np.integer)):
        return int(observation).to_bytes(8, "little", signed=True)
    data = np.ascontiguousarray(observation)
    return hashlib.blake2b(data.tobytes(), digest_size=16).digest()


class ChoiceMemory:
    """How often each option was started in each state during one episode.

    Args:
        n_options: Number of options.
    """

    def __init__(self, n_options: int) -> None:
        self.n_options = n_options
        self._started: dict[bytes, np.ndarray] = {}

    def reset(self) -> None:
        """Forget everything (a new episode)."""
        self._started.clear()

    def tried(self, key: bytes) -> np.ndarray:
        """``int64[n]``: how often each option was started in the state ``key`` (a copy)."""
        row = self._started.get(key)
        return np.zeros(self.n_options, dtype=np.int64) if row is None else row.copy()

    def record(self, key: bytes, option: int) -> None:
        """Option ``option`` starts in the state ``key``."""
        row = self._started.setdefault(key, np.zeros(self.n_options, dtype=np.int64))
        row[option] += 1


def untried(available: np.ndarray, tried: np.ndarray) -> np.ndarray:
    """The available options started least often here (all of them on a first visit)."""
    available = np.asarray(available, dtype=bool)
    counts = np.where(available, np.asarray(tried, dtype=np.int64), np.iinfo(np.int64).max)
    return available & (counts == counts.min())


#: ``β_ω(s)`` above which the deterministic deployment rules (``threshold``, ``preferred``,
#: ``loop_free``) treat a termination as firing.
GREEDY_THRESHOLD = 0.5


def deployed_termination(mode: str, beta: Any, best: Any = None, running: Any = None,
                         draw: Any = None, value_better: Any = None) -> Any:
    """Whether the running option terminates at deployment under ``greedy_termination=mode``
    (:class:`oi.agents.config.InterruptionSettings`), for one agent (scalars) or many (NumPy
    arrays of the same shape). The running option had not reached its natural end; the caller
    starts the most preferred available option where it terminates.

    Args:
        mode: ``"threshold"``: ``β_ω(s) > 1/2``; ``"sampled"``: ``draw < β_ω(s)``;
            ``"preferred"`` and ``"loop_free"``: ``β_ω(s) > 1/2`` and another option is preferred
            (``best != running``); ``"value"``: another option has a higher learned value
            (``value_better``, tabular agents); ``"never"``: never.
        beta: ``β_ω(s)`` of the running option.
        best: The most preferred available option (``preferred``, ``loop_free``).
        running: The running option (``preferred``, ``loop_free``).
        draw: A uniform number in [0, 1) per agent (``sampled`` only: draw it only then).
        value_better: ``value``: whether ``max_ω' Q_Ω(s, ω') > Q_Ω(s, ω)``.

    Returns:
        A bool, or a bool array of ``beta``'s shape.
    """
    if mode == "never":
        return np.zeros(np.shape(beta), dtype=bool) if np.ndim(beta) else False
    if mode == "sampled":
        return draw < beta
    if mode == "threshold":
        return beta > GREEDY_THRESHOLD
    if mode in ("preferred", "loop_free"):
        return (beta > GREEDY_THRESHOLD) & (best != running)
    if mode == "value":
        return value_better
    raise ValueError(f"greedy_termination must be one of threshold, sampled, preferred, value, "
                     f"never, loop_free; got {mode!r}")
