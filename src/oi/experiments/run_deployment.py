"""Which policy a trained deep run deploys, chosen on validation starts of its own training
distribution and recorded in the run folder (``deployment.json``), which ``oi eval`` reads.

A deep run can deploy its greedy policy (the most probable option or action, terminations as the
agent's ``greedy_termination`` says: deterministic) or its sampled policy (its own behaviour).
Which one works is a property of the trained weights, not of the method: on the exploration
agent, a greedy rule that works after one run can cycle after another (``docs/deep.md``,
"Deployment"). So a run measures both, from the same :data:`VALIDATION_STARTS` starts of its own
environment and map (reset seeds ``VALIDATION_SEED + k``, not the evaluation's default seeds
``10,000 + k``, and never the maps an evaluation names), and records the one that
:data:`RULE` picks with the figures that justified it. ``oi eval RUN --seed 1000000 --episodes
10 [--sample]`` replays the validation episodes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from oi.agents.deep.config import EXPLORATION_ID
from oi.errors import ConfigError
from oi.experiments.evaluate import load_policy, policy_episode
from oi.runners.checkpoint import load_checkpoint
from oi.utils.atomic import write_json

#: Reset seed of the first validation start (start ``k``: ``VALIDATION_SEED + k``).
VALIDATION_SEED = 1_000_000
#: Validation starts per policy, by default.
VALIDATION_STARTS = 10
#: Most validation starts a run may ask for.
MAX_VALIDATION_STARTS = 1000
#: File name of the choice inside a run folder.
DEPLOYMENT_NAME = "deployment.json"
#: How the choice is made, as recorded.
RULE = ("the policy that succeeds from more validation starts, then the one with fewer mean steps "
        "(a failure counts the step cap); the greedy one on a tie")


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    reached = [r["steps"] for r in rows if r["success"]]
    return {
        "starts": len(rows),
        "successes": len(reached),
        "mean_steps": sum(r["steps"] for r in rows) / len(rows),
        "mean_steps_to_threshold": sum(reached) / len(reached) if reached else None,
        "steps": [r["steps"] for r in rows],
    }


def choose(greedy: dict[str, Any], sampled: dict[str, Any]) -> str:
    """``"greedy"`` or ``"sampled"`` by :data:`RULE`, from the two validation summaries."""
    def key(s: dict[str, Any]) -> tuple[int, float]:
        return -int(s["successes"]), float(s["mean_steps"])

    return "sampled" if key(sampled) < key(greedy) else "greedy"


def checkpoint_counters(path: str | Path) -> dict[str, int]:
    """``frames`` and ``updates`` of a run folder's checkpoint (what a choice was made for)."""
    counters = load_checkpoint(Path(path))["counters"]
    return {"frames": int(counters["frames"]), "updates": int(counters["updates"])}


def choose_deployment(path: str | Path, *, starts: int = VALIDATION_STARTS,
                      trust_code: bool = False) -> dict[str, Any]:
    """Measure the run's greedy and sampled policies on ``starts`` validation starts, pick one
    by :data:`RULE`, and write ``deployment.json`` into the run folder (atomically).

    Returns:
        The document: ``policy`` (``"greedy"`` or ``"sampled"``), ``greedy_termination`` (the
        greedy rule measured; None for AC), ``rule``, ``validation`` (seeds, map, step cap and
        one summary per policy) and ``checkpoint`` (the counters of the weights measured).

    Args:
        path: The run folder.
        starts: Validation starts per policy.
        trust_code: Import a module the folder's config names (:func:`oi.runners.trust.check_trusted`).

    Raises:
        ConfigError: ``starts`` out of range; CheckpointError: no usable run folder;
        UntrustedCodeError: the folder names a module and ``trust_code`` is false.
    """
    if isinstance(starts, bool) or not isinstance(starts, int) or not 1 <= starts <= MAX_VALIDATION_STARTS:
        raise ConfigError(f"validation starts must be an integer in [1, {MAX_VALIDATION_STARTS}], "
                          f"got {starts!r}")
    torch.set_num_threads(1)
    model, agent, run = load_policy(path, trust_code=trust_code)
    seeds = [VALIDATION_SEED + k for k in range(starts)]
    summaries = {
        name: _summary([policy_episode(model, agent, run, s, greedy=name == "greedy") for s in seeds])
        for name in ("greedy", "sampled")
    }
    doc = {
        "policy": choose(summaries["greedy"], summaries["sampled"]),
        "greedy_termination": getattr(agent, "greedy_termination", None),
        "rule": RULE,
        "validation": {
            "env_id": run.env_id,
            "map": run.env_kwargs.get("maps") or run.env_kwargs.get("map_name") or run.map_name,
            "coverage_threshold": _threshold(run),
            "max_episode_steps": run.max_episode_steps,
            "seeds": seeds,
            **summaries,
        },
        "checkpoint": checkpoint_counters(path),
    }
    write_json(Path(path) / DEPLOYMENT_NAME, doc)
    return doc


def _threshold(run: Any) -> float | None:
    """The coverage that counts as success on the exploration environment (None elsewhere)."""
    if run.env_id != EXPLORATION_ID:
        return None
    value = run.env_kwargs.get("coverage_threshold", 0.95)
    return float(value) if isinstance(value, (int, float)) else 0.95


def read_deployment(path: str | Path) -> dict[str, Any] | None:
    """The run folder's recorded choice, if there is one for its current checkpoint (None when
    there is none, it is unreadable, or the checkpoint has changed since: resumed or retrained).

    Raises:
        CheckpointError: no readable checkpoint.
    """
    file = Path(path) / DEPLOYMENT_NAME
    if not file.is_file():
        return None
    try:
        doc = json.loads(file.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(doc, dict) or doc.get("policy") not in ("greedy", "sampled"):
        return None
    if doc.get("checkpoint") != checkpoint_counters(path):
        return None
    return doc


def run_deployment(path: str | Path, *, starts: int = VALIDATION_STARTS,
                   trust_code: bool = False) -> tuple[dict[str, Any], bool]:
    """The run's choice: the recorded one, or one measured now (and recorded; ``trust_code``: see
    :func:`choose_deployment`); and whether it was measured now."""
    doc = read_deployment(path)
    if doc is not None:
        return doc, False
    return choose_deployment(path, starts=starts, trust_code=trust_code), True


def policy_label(doc: dict[str, Any], policy: str | None = None) -> str:
    """``"sampled"``, ``"greedy (loop_free)"`` or, for AC, ``"greedy"``."""
    policy = policy or doc["policy"]
    rule = doc.get("greedy_termination")
    return f"greedy ({rule})" if policy == "greedy" and rule else policy


def describe(doc: dict[str, Any]) -> str:
    """One line: which policy the run deploys, and the validation figures that chose it."""
    v = doc["validation"]
    threshold = v.get("coverage_threshold")
    goal = f"reached {threshold:.0%} coverage" if threshold is not None else "succeeded"

    def part(name: str, verb: str) -> str:
        s = v[name]
        steps = s["mean_steps_to_threshold"]
        mean = f" (mean {steps:.0f} steps)" if steps is not None else ""
        return f"{policy_label(doc, name)}{verb} in {s['successes']}{mean}"

    return (f"deploying the {policy_label(doc)} policy: of {v['greedy']['starts']} validation starts "
            f"on the training map, {part('greedy', ' ' + goal)}, {part('sampled', '')}")
