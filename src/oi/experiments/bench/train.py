"""Training speed, end to end with the real environment: frames per second of A3C and A2C, on
this machine's processes or on a Ray cluster (:func:`bench_train_ray`, the figures the scaling
model of ``docs/ray.md`` rests on)."""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from typing import Any

import numpy as np
import torch

from oi.agents.deep.config import RunConfig, agent_config, check_segment
from oi.experiments.budget import check_frames
from oi.runners.ray_cluster import Backend, current_backend


def bench_train(
    *,
    workers: int = 16,
    sync_frames: int = 24_000,
    async_frames: int = 6_000,
    map_name: str = "default",
    agent: str = "oi",
    rollout_steps: int | None = None,
    threads: int = 0,
    modes: tuple[str, ...] = ("sync", "async"),
    envs_per_worker: int = 1,
) -> dict[str, Any]:
    """Train briefly in each mode (and on the GPU where one exists); frames per second of each.

    ``envs_per_worker`` is A3C's (:class:`oi.agents.deep.config.RunConfig`): the async run's
    ``workers`` environments stepped by ``workers / envs_per_worker`` processes.

    Each figure counts every environment step from the first reset to the stop, network,
    environment, logging and updates included (startup of the processes excluded; A3C's
    ``async_fps`` counts from the fork of its workers, ``async_running_fps`` from the moment
    every worker has applied an update). Then the learner's ceiling (:func:`learner_ceiling`, at
    the sync run's thread count; the median of its updates timed before the runs and after them,
    so that a load that shifts meanwhile weighs on both sides) and each mode's ratio to it
    (:func:`ceiling_ratios`), measured in the same run, with the cores each measurement kept busy
    (``*_cores``). On the
    ``ray`` backend (the current one, see :func:`oi.runners.ray_cluster.use_backend`) this is
    :func:`bench_train_ray` instead.
    """
    from oi.runners.train import train

    backend = current_backend()
    if backend.is_ray:
        return bench_train_ray(backend, frames=async_frames, map_name=map_name, agent=agent,
                               rollout_steps=rollout_steps,
                               modes=tuple(m for m in ("async", "sync") if m in modes))

    fields = {} if rollout_steps is None else {"rollout_steps": rollout_steps}
    config = agent_config(agent, **fields)
    results: dict[str, Any] = {
        "workers": workers,
        "agent": agent,
        "map": map_name,
        "rollout_steps": config.rollout_steps,
        "envs_per_worker": envs_per_worker,
    }
    # Sync first: the 1-minute load average the automatic thread count reads would otherwise
    # still count the 16 async workers that just finished.
    settings = [(m, "cpu", sync_frames if m == "sync" else async_frames) for m in modes]
    if torch.cuda.is_available() and "sync" in modes:
        settings.append(("sync", "cuda", sync_frames))
    check_frames(sum(frames for _, _, frames in settings), "--sync-frames and --async-frames",
                 "lower them")
    runs = [RunConfig(map_name=map_name, workers=workers, mode=mode, total_frames=frames,
                      device=device, checkpoint_every=10**9, checkpoint_seconds=1e9, threads=threads,
                      envs_per_worker=envs_per_worker if mode == "async" else 1)
            for mode, device, frames in settings]  # every setting is checked before the first runs
    for run in runs:
        check_segment(config, run)
    threads_now = threads or 1
    with CpuMeter() as before:  # the ceiling at both ends of the runs: a load that shifts meanwhile
        first = ceiling_times(config, runs[0], threads=threads_now)  # counts half on each side
    for (mode, device, _), run in zip(settings, runs, strict=True):
        with tempfile.TemporaryDirectory(prefix="oi-bench-") as tmp, CpuMeter() as meter:
            _, counters = train(config, run, tmp, show_progress=False)
        key = mode if device == "cpu" else f"{mode}_{device}"
        results[f"{key}_fps"] = round(float(counters["fps"]), 1)
        if mode == "async":
            results["async_running_fps"] = round(float(counters["running_fps"]), 1)
        if device == "cpu":
            results[f"{key}_cores"] = round(meter.cores, 2)
        if mode == "sync" and device == "cpu":
            results["sync_threads"] = torch.get_num_threads()
    if int(results.get("sync_threads", threads_now)) != threads_now:  # calibrated: measure again
        threads_now = int(results["sync_threads"])
        with CpuMeter() as before:
            first = ceiling_times(config, runs[0], threads=threads_now)
    with CpuMeter() as after:
        times = first + ceiling_times(config, runs[0], threads=threads_now)
    batch = runs[0].workers * config.rollout_steps
    ceiling = batch / statistics.median(times)
    results["ceiling_fps"] = round(ceiling, 1)
    results["ceiling_threads"] = int(threads_now)
    results["ceiling_cores"] = round((before.cores + after.cores) / 2, 2)
    results.update(ceiling_ratios(results))
    return results


def ceiling_ratios(results: dict[str, Any]) -> dict[str, float]:
    """Each mode's frames per second over the ceiling's (``sync_vs_ceiling``,
    ``async_vs_ceiling``), and the same per core used (``..._per_core``).

    A3C's ratio is of ``async_running_fps`` (once every worker has started; the sync run's start
    is outside its clock too) where there is one. The per-core ratios divide each figure by the
    cores its processes kept busy on average (``*_cores``: CPU seconds over wall seconds):
    frames per CPU second against the ceiling's, which holds when other work on the machine
    takes cores from one measurement and not the other (the kernel shares the cores between
    sessions, so 16 workers and the one-process ceiling get unequal shares under load).
    """
    ceiling = results["ceiling_fps"]
    ratios = {}
    for mode in ("sync", "async"):
        fps = results.get(f"{mode}_running_fps", math.nan)
        if not math.isfinite(fps):
            fps = results.get(f"{mode}_fps", math.nan)
        if not math.isfinite(fps) or ceiling <= 0:
            continue
        ratios[f"{mode}_vs_ceiling"] = round(fps / ceiling, 3)
        cores, ceiling_cores = results.get(f"{mode}_cores", 0.0), results.get("ceiling_cores", 0.0)
        if cores > 0 and ceiling_cores > 0:
            ratios[f"{mode}_vs_ceiling_per_core"] = round(fps / cores / (ceiling / ceiling_cores), 3)
    return ratios


class CpuMeter:
    """CPU seconds of this process and of its finished children (A3C's supervisor and workers)
    over the wall seconds of a ``with`` block: ``cores``, the cores they kept busy on average."""

    def __enter__(self) -> CpuMeter:
        self._wall, self._cpu = time.perf_counter(), self._now()
        self.cores = math.nan
        return self

    def __exit__(self, *exc: object) -> None:
        wall = time.perf_counter() - self._wall
        self.cores = (self._now() - self._cpu) / wall if wall > 0 else math.nan

    @staticmethod
    def _now() -> float:
        try:
            import resource
        except ImportError:  # pragma: no cover - not on Unix: this process alone
            return time.process_time()
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        return time.process_time() + children.ru_utime + children.ru_stime


def learner_ceiling(agent: Any, run: RunConfig, *, threads: int = 1, repeats: int = 15) -> float:
    """Frames per second of the learner alone: a forward pass, a backward pass and an Adam step of
    the run's network on one update's batch (``workers x rollout_steps`` observations, random
    pixels of the run's observation shape) at ``threads`` torch threads, the median of ``repeats``
    after two warm-up steps. No environment, no rollout, no transfer: what a runner would reach
    if everything but the update were free (the yardstick of ``oi bench train``'s ratios)."""
    times = ceiling_times(agent, run, threads=threads, repeats=repeats)
    return run.workers * agent.rollout_steps / statistics.median(times)


def ceiling_times(agent: Any, run: RunConfig, *, threads: int = 1, repeats: int = 15) -> list[float]:
    """The seconds of each of ``repeats`` updates of :func:`learner_ceiling` (after two warm-up
    steps)."""
    from oi.agents.deep.learner import make_optimizer
    from oi.agents.deep.network import build_network
    from oi.runners.envs import network_spec

    before = torch.get_num_threads()
    torch.set_num_threads(max(1, threads))
    try:
        spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
        model = build_network(agent, *spec)
        optimizer = make_optimizer(list(model.parameters()), agent, run)
        batch = run.workers * agent.rollout_steps
        generator = torch.Generator().manual_seed(0)
        observation = torch.randint(0, 256, (batch, *spec.observation_shape), dtype=torch.uint8,
                                    generator=generator)
        features = (torch.rand((batch, spec.n_choices, spec.n_features), generator=generator)
                    if spec.n_features else None)
        times = []
        for k in range(repeats + 2):
            began = time.perf_counter()
            out = model(observation, features)
            loss = out.logits.square().mean() + out.value.square().mean()
            if out.termination_prob is not None:
                loss = loss + out.termination_prob.mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            if k >= 2:
                times.append(time.perf_counter() - began)
        return times
    finally:
        torch.set_num_threads(before)


#: Worker counts of the Ray benchmark.
RAY_WORKERS = (1, 2, 4)


def _transfer_costs(ray: Any, n_floats: int, repeats: int = 20) -> dict[str, float]:
    """Median milliseconds of: a trivial actor call, ``ray.put`` of the weights, sending them to
    an actor (put and call), and a call that sends them and gets a vector as large back (one
    A3C update's traffic)."""

    class Echo:
        def size(self, weights: np.ndarray) -> int:
            return int(weights.shape[0])

        def back(self, weights: np.ndarray) -> np.ndarray:
            return np.zeros_like(weights)

        def nothing(self) -> None:
            return None

    actor = ray.remote(Echo).options(num_cpus=0).remote()
    weights = np.random.default_rng(0).random(n_floats, dtype=np.float32)
    ray.get(actor.size.remote(weights))

    def median_ms(call: Any) -> float:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            call()
            times.append(time.perf_counter() - t0)
        return round(1e3 * statistics.median(times), 2)

    costs = {
        "trivial_call_ms": median_ms(lambda: ray.get(actor.nothing.remote())),
        "put_weights_ms": median_ms(lambda: ray.put(weights)),
        "send_weights_to_actor_ms": median_ms(lambda: ray.get(actor.size.remote(ray.put(weights)))),
        "weights_out_and_gradients_back_ms": median_ms(
            lambda: ray.get(actor.back.remote(ray.put(weights)))),
    }
    ray.kill(actor)
    return costs


def bench_train_ray(
    backend: Backend,
    *,
    workers: tuple[int, ...] = RAY_WORKERS,
    frames: int = 6_000,
    map_name: str = "default",
    agent: str = "oi",
    rollout_steps: int | None = None,
    modes: tuple[str, ...] = ("async", "sync"),
) -> dict[str, Any]:
    """Frames per second of training on Ray with 1, 2 and 4 rollout workers, A3C and A2C, and
    the costs the scaling model rests on (the learner's time per update, sending the weights).

    ``frames`` is per worker count (at least 400 frames per worker). Each worker has one
    environment in both modes (A2C then averages the workers' gradients into one update).
    """
    from oi.agents.deep.network import build_network
    from oi.runners.envs import network_shape
    from oi.runners.ray_cluster import ray_session
    from oi.runners.train import train

    fields = {} if rollout_steps is None else {"rollout_steps": rollout_steps}
    config = agent_config(agent, **fields)
    check_frames(len(modes) * sum(max(frames, 400 * n) for n in workers), "--async-frames per "
                 f"worker count ({len(workers)} counts, {len(modes)} modes)", "lower it")
    results: dict[str, Any] = {"backend": "ray", "agent": agent, "map": map_name,
                               "rollout_steps": config.rollout_steps}
    with ray_session(backend) as ray:
        results["cluster_cpus"] = int(ray.cluster_resources().get("CPU", 0))
        results["nodes"] = sum(1 for node in ray.nodes() if node.get("Alive"))
        probe = RunConfig(map_name=map_name, workers=1)
        n_choices, shape = network_shape(probe, options=config.uses_options)
        n_floats = sum(p.numel() for p in build_network(config.agent, n_choices, shape).parameters())
        results["weights_mb"] = round(4 * n_floats / 2**20, 2)
        results.update(_transfer_costs(ray, n_floats))
        for mode in modes:
            for n in workers:
                run = RunConfig(map_name=map_name, workers=n, mode=mode,
                                total_frames=max(frames, 400 * n), checkpoint_every=10**9,
                                checkpoint_seconds=1e9)
                with tempfile.TemporaryDirectory(prefix="oi-bench-") as tmp:
                    _, counters = train(config, run, tmp, show_progress=False, tensorboard=False,
                                        backend=backend, actors=n)
                key = f"{mode}_{n}"
                results[f"{key}_fps"] = round(float(counters["fps"]), 1)
                results[f"{key}_updates_per_s"] = round(float(counters["updates_per_s"]), 1)
                results[f"{key}_learner_ms_per_update"] = round(1e3 * counters["learner_s_per_update"], 2)
                results[f"{key}_put_ms_per_update"] = round(1e3 * counters["put_s_per_update"], 2)
    return results
