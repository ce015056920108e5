"""What options that describe themselves cost: the features per step of the exploration task's
planner options, and the scored heads' forward pass against the per-option heads'.

* **Features**: the same episode steps (a fixed schedule of option choices and interruptions)
  through an :class:`oi.options.OptionsWrapper` with and without features (describing the
  options changes nothing they do, ``tests/options/library/test_target_features.py``), timed
  apart: the whole step and, within it, :meth:`oi.options.OptionSet.features`.
* **Heads**: the network of a run over these options with the paper's per-option heads and with
  scored heads, forward passes without gradient at B = 1 (an A3C worker acting) and B = 16 (A2C
  acting), and the update's forward and backward pass over a segment (B = 80); also the heads
  alone, on a given embedding.

Medians over repeats, one torch thread (the timings vary with the machine's load: compare the
ratios, measured in the same run).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
import torch

from oi.agents.deep.config import agent_config
from oi.agents.deep.network import OptionInterruptionNet, build_network
from oi.envs.exploration.env import ExplorationEnv
from oi.options import OptionsWrapper
from oi.options.library import resolve_options


def _schedule(seed: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.random((steps, 64)), rng.random(steps) < 0.1


def _episode_steps(map_name: str, options: str, steps: int, seed: int, features: bool) -> dict[str, float]:
    """Seconds of ``steps`` wrapper steps (resets excluded) and of the features within them."""
    env = OptionsWrapper(ExplorationEnv(map_name=map_name), resolve_options(options), features=features)
    spent = [0.0]
    describe = env.options.features

    def timed(*args: Any, **kwargs: Any) -> np.ndarray:
        began = time.perf_counter()
        try:
            return describe(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - began

    env.options.features = timed  # type: ignore[method-assign]
    draws, interrupt = _schedule(seed, steps)
    _, info = env.reset(seed=seed)
    total, episode = 0.0, 0
    for t in range(steps):
        available = info["option_available"]
        start = env.running_option < 0 or bool(interrupt[t])
        if start:
            w = int(np.argmax(np.where(available, draws[t, : len(available)], -1.0)))
        else:
            w = env.running_option
        began = time.perf_counter()
        _, _, terminated, truncated, info = env.step((w, start))
        total += time.perf_counter() - began
        if terminated or truncated:
            episode += 1
            spent_before = spent[0]
            _, info = env.reset(seed=seed + episode)
            spent[0] = spent_before  # the reset's features are not a step's
    return {"step_s": total, "features_s": spent[0]}


def _interleaved_medians(calls: dict[str, tuple[Callable[[], Any], int]], repeats: int) -> dict[str, float]:
    """Median over ``repeats`` of the mean seconds of ``inner`` calls of each ``(call, inner)``;
    the calls take turns within each repeat, so that a change of load hits them alike."""
    times: dict[str, list[float]] = {key: [] for key in calls}
    for call, _ in calls.values():
        call()
    for _ in range(repeats):
        for key, (call, inner) in calls.items():
            began = time.perf_counter()
            for _ in range(inner):
                call()
            times[key].append((time.perf_counter() - began) / inner)
    return {key: float(np.median(values)) for key, values in times.items()}


def _net_calls(net: OptionInterruptionNet, shape: tuple[int, ...], n: int, d: int,
               generator: torch.Generator) -> dict[str, tuple[Callable[[], Any], int]]:
    """One network's forward passes (no gradient) at B = 1 and 16, its heads alone on a given
    embedding, and the update's forward and backward pass at B = 80; ``d`` 0 for the per-option
    heads (no features)."""
    calls: dict[str, tuple[Callable[[], Any], int]] = {}
    for B in (1, 16):
        obs = torch.randint(0, 256, (B, *shape), dtype=torch.uint8, generator=generator)
        phi = torch.randn(B, n, d, generator=generator) if d else None
        with torch.no_grad():
            h = net.torso(obs)
        calls[f"forward_B{B}_us"] = (torch.no_grad()(partial(net, obs, phi)), 20)
        calls[f"heads_only_B{B}_us"] = (torch.no_grad()(partial(net.head_outputs, h, phi)), 50)
    obs = torch.randint(0, 256, (80, *shape), dtype=torch.uint8, generator=generator)
    phi = torch.randn(80, n, d, generator=generator) if d else None

    def update() -> None:
        net.zero_grad(set_to_none=True)
        result = net(obs, phi)
        assert result.termination_prob is not None
        (result.logits.sum() + result.value.sum() + result.termination_prob.sum()).backward()

    calls["update_B80_us"] = (update, 3)
    return calls


def _heads_costs(spec_env: OptionsWrapper, repeats: int, hidden: int) -> dict[str, Any]:
    n = len(spec_env.options)
    d = spec_env.options.n_features
    shape = tuple(int(s) for s in spec_env.observation_space.shape)  # type: ignore[union-attr]
    torch.manual_seed(0)
    generator = torch.Generator().manual_seed(0)
    nets = {"per_option": build_network(agent_config("oi"), n, shape),
            "scored": build_network(agent_config("oi", heads="scored", score_hidden=hidden), n, shape, d)}
    calls = {}
    for kind, net in nets.items():
        assert isinstance(net, OptionInterruptionNet)
        for key, call in _net_calls(net, shape, n, d if kind == "scored" else 0, generator).items():
            calls[(kind, key)] = call
    flat = _interleaved_medians({f"{kind}/{key}": call for (kind, key), call in calls.items()}, repeats)
    out: dict[str, Any] = {"options": n, "features": d, "observation_shape": list(shape),
                           "score_hidden": hidden}
    for kind, net in nets.items():
        row = {key.split("/", 1)[1]: round(1e6 * t, 1) for key, t in flat.items() if key.startswith(kind)}
        out[kind] = {**row, "parameters": float(sum(p.numel() for p in net.parameters()))}
    out["ratios"] = {k: round(out["scored"][k] / out["per_option"][k], 3)
                     for k in out["scored"] if k != "parameters"}
    return out


def bench_features(*, maps: tuple[str, ...] = ("default",), options: str = "targets-8", steps: int = 300,
                   repeats: int = 5, seed: int = 0, hidden: int = 64) -> dict[str, Any]:
    """The cost of the features per step and of the scored heads (see the module docstring).

    Args:
        maps: Exploration maps to step on.
        options: The option library (one that describes itself: ``targets-K``, ``planners``).
        steps: Steps per repeat and map.
        repeats: Repeats (medians are reported).
        seed: Seed of the episodes and of the choice schedule.
        hidden: Hidden units of the scorers.
    """
    torch.set_num_threads(1)
    result: dict[str, Any] = {"options": options, "steps": steps, "repeats": repeats, "seed": seed,
                              "maps": {}}
    for map_name in maps:
        on, off, inside = [], [], []
        for r in range(repeats):  # interleaved, so that a change of load hits both
            with_features = _episode_steps(map_name, options, steps, seed + 100 * r, True)
            without = _episode_steps(map_name, options, steps, seed + 100 * r, False)
            on.append(1e6 * with_features["step_s"] / steps)
            inside.append(1e6 * with_features["features_s"] / steps)
            off.append(1e6 * without["step_s"] / steps)
        result["maps"][map_name] = {
            "step_with_features_us": round(float(np.median(on)), 1),
            "step_without_features_us": round(float(np.median(off)), 1),
            "features_us": round(float(np.median(inside)), 1),
            "features_share": round(float(np.median(inside)) / float(np.median(on)), 3),
        }
    probe = OptionsWrapper(ExplorationEnv(map_name=maps[0]), resolve_options(options))
    result["heads"] = _heads_costs(probe, repeats, hidden)
    return result


def format_bench_features(result: dict[str, Any]) -> str:
    """The result as plain text tables."""
    lines = [f"options {result['options']}: per step, medians of {result['repeats']} x "
             f"{result['steps']} steps",
             f"{'map':<20} {'step (us)':>10} {'no features':>12} {'features (us)':>14} {'share':>6}"]
    for name, row in result["maps"].items():
        lines.append(f"{name:<20} {row['step_with_features_us']:>10.0f} "
                     f"{row['step_without_features_us']:>12.0f} {row['features_us']:>14.0f} "
                     f"{row['features_share']:>6.1%}")
    heads = result["heads"]
    lines.append(f"heads over {heads['options']} options, {heads['features']} features "
                 f"(scorers of {heads['score_hidden']} hidden units), microseconds, one thread")
    keys = [k for k in heads["per_option"] if k != "parameters"]
    lines.append(f"{'':<12}" + "".join(f"{k.removesuffix('_us'):>16}" for k in keys) + f"{'parameters':>12}")
    for kind in ("per_option", "scored"):
        row = heads[kind]
        cells = "".join(f"{row[k]:>16.0f}" for k in keys)
        lines.append(f"{kind:<12}{cells}{row['parameters']:>12.0f}")
    lines.append(f"{'scored/per':<12}" + "".join(f"{heads['ratios'][k]:>16.2f}" for k in keys))
    return "\n".join(lines)
