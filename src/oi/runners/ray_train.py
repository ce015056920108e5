"""Deep training on a Ray cluster: rollout workers are Ray actors, the learner is the driver.

Each :class:`RolloutWorker` actor owns its environments (:class:`oi.runners.envs.EnvBatch`, the
options running with them), a copy of the network and its actor; it samples a segment with the
weights it is sent (:class:`oi.runners.rollout.SegmentCollector`), computes the gradients of the
segment's loss (:func:`oi.agents.deep.learner.segment_loss`, the same code as the local runners)
and sends them back. The learner owns the network and Adam, and applies the gradients:

* ``mode="async"`` (A3C, the paper's): one environment per worker; each worker's clipped
  gradients are applied as soon as they arrive, and that worker's next task carries the new
  weights (one ``ray.put`` per update). Workers run at their own pace; their gradients are as
  stale as the updates applied while they sampled (as in A3C).
* ``mode="sync"`` (A2C with remote environment workers): the ``workers`` environments are split
  over ``actors`` actors; every update sends one set of weights to all, and averages their
  gradients (weighted by environments), so the update is the local A2C's over the same
  ``T x B`` segment, with the backward pass spread over the actors.

Placement: each worker asks for one CPU where the nodes have room, else for the largest share
that places them all, each on one node (:func:`actor_cpus`); Ray reserves every worker's share at
once (a placement group, spread over the nodes) before any is created, and a reservation that is
not placed within :data:`PLACEMENT_TIMEOUT_S` stops the run in one line instead of waiting.

Failures: a worker whose process or node dies is restarted by Ray (``max_restarts``); the learner
reseeds it from the master seed, its index and its restart count
(:func:`oi.runners.async_.restart_seeds`), logs the restart (one line, ``restarts.csv``) and goes
on; its episode counts continue. A worker lost more than ``max_restarts`` times stops the run with
a checkpoint. The learner writes the same checkpoints as the local runners (every
``checkpoint_every`` updates and ``checkpoint_seconds``), so a killed driver resumes with
``--resume``; ``workers.json`` in the run folder says which process on which node runs which worker.
"""

from __future__ import annotations

import math
import os
import socket
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import (
    DeepActorCriticConfig,
    RunConfig,
    agent_config_from_dict,
    run_config_from_dict,
)
from oi.agents.deep.learner import Learner, make_optimizer
from oi.agents.deep.network import build_network
from oi.errors import ConfigError
from oi.runners.async_ import MAX_RESTARTS, restart_seeds
from oi.runners.envs import EnvBatch, env_seeds, network_spec
from oi.runners.loop import RunLoop
from oi.runners.progress import RunStoppedError
from oi.runners.ray_cluster import Backend, require_ray
from oi.runners.rollout import SegmentCollector
from oi.runners.run_folder import RunFolder, init_weights, load_weights
from oi.utils.atomic import write_json

#: Seconds between checks of the stop rule while no worker reports.
WAIT_S = 0.5
#: Seconds a lost worker may take to be restarted by Ray before the run stops.
RESTART_TIMEOUT_S = 300.0
#: Seconds Ray may take to reserve the CPUs of every rollout worker before the run is refused.
PLACEMENT_TIMEOUT_S = 60.0
#: The smallest share of a CPU a rollout worker is given.
MIN_ACTOR_CPUS = 0.01


def flat_parameters(model: nn.Module) -> np.ndarray:
    """Every parameter of ``model`` in one ``float32`` vector (a copy): what is sent to workers."""
    return torch.nn.utils.parameters_to_vector(model.parameters()).detach().cpu().numpy().copy()


def load_flat_parameters(model: nn.Module, flat: np.ndarray) -> None:
    """Set ``model``'s parameters from :func:`flat_parameters`' vector."""
    with torch.no_grad():
        torch.nn.utils.vector_to_parameters(torch.from_numpy(np.array(flat, copy=True)), model.parameters())


def flat_gradients(model: nn.Module, flat: np.ndarray) -> list[torch.Tensor]:
    """One gradient per parameter of ``model`` from one vector in :func:`flat_parameters`' order."""
    vector = torch.from_numpy(np.array(flat, dtype=np.float32, copy=True))
    grads, offset = [], 0
    for p in model.parameters():
        n = p.numel()
        grads.append(vector[offset:offset + n].view_as(p).clone())
        offset += n
    return grads


def set_flat_gradients(model: nn.Module, flat: np.ndarray) -> None:
    """Set ``model``'s ``.grad`` from one vector in :func:`flat_parameters`' order."""
    for p, g in zip(model.parameters(), flat_gradients(model, flat), strict=True):
        p.grad = g


def split_environments(n_envs: int, actors: int) -> list[list[int]]:
    """Environment indices of each actor: contiguous, as even as possible."""
    base, extra = divmod(n_envs, actors)
    groups, start = [], 0
    for k in range(actors):
        size = base + (1 if k < extra else 0)
        groups.append(list(range(start, start + size)))
        start += size
    return groups


class RolloutWorker:
    """A rollout worker (a Ray actor): samples segments and returns the gradients of their loss.

    Args:
        agent: The agent's config as a dict (:meth:`DeepActorCriticConfig.to_dict`).
        run: The run's config as a dict.
        envs: Global indices of its environments (episode records carry them).
    """

    def __init__(self, agent: dict[str, Any], run: dict[str, Any], envs: list[int]) -> None:
        torch.set_num_threads(1)
        self.agent = agent_config_from_dict(agent)
        self.run = run_config_from_dict(run)
        self.envs = envs
        self.collector: SegmentCollector | None = None
        self.net: nn.Module | None = None

    def start(self, seeds: list[int], episodes_done: list[int]) -> dict[str, Any]:
        """(Re)build the environments, reset with ``seeds``, the network and the actor (its
        generator seeded with ``seeds[0]``); returns where this worker runs."""
        torch.manual_seed(seeds[0])
        env = EnvBatch(self.run, seeds, options=self.agent.uses_options, features=self.agent.uses_features,
                       worker_offset=self.envs[0], episodes_done=episodes_done)
        self.net = build_network(self.agent, env.n_choices, env.observation_shape, env.n_features)
        actor = Actor(self.agent, len(seeds), torch.Generator().manual_seed(seeds[0]),
                      episodes_done=episodes_done)
        self.collector = SegmentCollector(self.agent, env, actor)
        ray = require_ray()
        return {"pid": os.getpid(), "host": socket.gethostname(),
                "node": ray.get_runtime_context().get_node_id()}

    def gradients(self, weights: np.ndarray, clip: bool) -> tuple[Any, ...]:
        """One segment with ``weights``: its loss's gradients (clipped to the agent's
        ``max_grad_norm`` if ``clip``), the loss parts, finished episodes, frames and interruptions."""
        assert self.collector is not None and self.net is not None, "start() first"
        load_flat_parameters(self.net, weights)
        batch, finished = self.collector.collect(self.net)
        parts = Learner(self.agent, self.net).gradients(batch, clip=clip)
        grads = torch.nn.utils.parameters_to_vector(
            [p.grad if p.grad is not None else torch.zeros_like(p) for p in self.net.parameters()])
        frames = self.agent.rollout_steps * len(self.collector.envs)
        interruptions = float(np.sum(self.collector.actor.interruptions)) if self.agent.uses_options else 0.0
        return grads.numpy(), parts, finished, frames, interruptions


def actor_cpus(node_cpus: Sequence[float], actors: int) -> float:
    """CPUs to reserve for each of ``actors`` rollout workers so that all of them can be placed,
    each on one node, on nodes of ``node_cpus`` CPUs: one each where the nodes have room for
    that, else the largest share that fits (rounded down to 0.01, oversubscribed as the local
    A3C runs 16 processes on 2 cores). Three 1-CPU nodes and 4 workers: 0.49 each (two fit on a
    node), where an equal share of the total (0.74) fits once per node and leaves one unplaced.

    Raises:
        ConfigError: not even :data:`MIN_ACTOR_CPUS` each fits (one line, naming the nodes).
    """
    def room(share: float) -> int:
        return sum(math.floor(c / share + 1e-9) for c in node_cpus if c > 0)

    if room(1.0) >= actors:
        return 1.0
    candidates = sorted({c / k for c in node_cpus if c > 0 for k in range(1, actors + 1)}, reverse=True)
    best = next((share for share in candidates if room(share) >= actors), 0.0)
    share = math.floor(best * 100 - 1e-6) / 100
    if share < MIN_ACTOR_CPUS or room(share) < actors:
        raise ConfigError(
            f"{actors} Ray rollout workers cannot be placed on this cluster's live nodes (CPUs "
            f"{[round(c, 2) for c in node_cpus]}), even at {MIN_ACTOR_CPUS:g} CPU each; lower "
            "--workers or add nodes")
    return share


def _node_cpus(ray: Any) -> list[float]:
    """CPUs of each live node of the cluster."""
    return [float(n["Resources"].get("CPU", 0.0)) for n in ray.nodes() if n.get("Alive")]


def reserve_workers(ray: Any, actors: int, share: float, timeout: float | None = None) -> Any:
    """A placement group of ``actors`` bundles of ``share`` CPUs, spread over the nodes, once Ray
    has placed all of it: the rollout workers are created in its bundles, so a run either gets
    every worker placed or learns at once that it cannot.

    Args:
        ray: The ``ray`` module, connected.
        actors: Rollout workers.
        share: CPUs of each (:func:`actor_cpus`).
        timeout: Seconds to wait (None: :data:`PLACEMENT_TIMEOUT_S`).

    Raises:
        ConfigError: not placed within ``timeout`` seconds (other work holds the CPUs, or nodes
            went away); the group is removed.
    """
    from ray.util.placement_group import placement_group, remove_placement_group

    timeout = PLACEMENT_TIMEOUT_S if timeout is None else timeout
    group = placement_group([{"CPU": share}] * actors, strategy="SPREAD")
    ready, _ = ray.wait([group.ready()], timeout=timeout)
    if not ready:
        remove_placement_group(group)
        raise ConfigError(
            f"Ray could not place the {actors} rollout workers ({share:g} CPU each) within "
            f"{timeout:g} s: the cluster's live nodes have CPUs {[round(c, 2) for c in _node_cpus(ray)]} "
            "and other work may hold some; lower --workers, free the cluster or add nodes")
    return group


class _Workers:
    """The rollout workers of one run: placed, started, restarted when lost, released.

    Args:
        ray: The ``ray`` module, connected.
        agent, run: The configs the workers are built from.
        loop: The run's loop (its restart log, logs and counters).
        backend: Recorded in ``workers.json``.
        actors: Sync mode: rollout actors (default: ``min(workers, cluster CPUs)``).
        max_restarts: Restarts of one lost worker before the run stops instead.
    """

    def __init__(self, ray: Any, agent: DeepActorCriticConfig, run: RunConfig, loop: RunLoop,
                 backend: Backend | None, actors: int | None, max_restarts: int) -> None:
        from ray.util.scheduling_strategies import PlacementGroupSchedulingStrategy

        self.ray, self.run, self.loop, self.max_restarts = ray, run, loop, max_restarts
        synchronous = run.mode == "sync"
        cluster_cpus = int(ray.cluster_resources().get("CPU", 1))
        self.n = min(run.workers, actors or max(1, cluster_cpus)) if synchronous else run.workers
        self.groups = (split_environments(run.workers, self.n) if synchronous
                       else [[i] for i in range(run.workers)])
        share = actor_cpus(_node_cpus(ray), self.n)  # before any actor: refused in one line
        self.reservation = reserve_workers(ray, self.n, share)
        remote_class = ray.remote(RolloutWorker)
        self.actors = [remote_class.options(
            num_cpus=share, max_restarts=max_restarts, max_task_retries=0,
            scheduling_strategy=PlacementGroupSchedulingStrategy(
                self.reservation, placement_group_bundle_index=k),
        ).remote(agent.to_dict(), run.to_dict(), group) for k, group in enumerate(self.groups)]
        self.placement: list[dict[str, Any]] = [{} for _ in self.groups]
        self.restarts = [0] * self.n
        self.where = {"backend": "ray", "address": backend.address if backend else None,
                      "mode": "A2C, remote environment workers" if synchronous else "A3C",
                      "actors": self.n, "cpus_per_actor": share, "ray_version": ray.__version__}

    def envs(self, k: int) -> int:
        """Environments of worker ``k``."""
        return len(self.groups[k])

    def write_placement(self) -> None:
        write_json(self.loop.folder.path / "workers.json", {**self.where, "workers": [
            {"worker": k, "environments": self.groups[k], "restarts": self.restarts[k], **self.placement[k]}
            for k in range(self.n)]})

    def _start(self, k: int, seeds: list[int], episodes: list[int]) -> Any:
        return self.actors[k].start.remote(seeds, [episodes[e] for e in self.groups[k]])

    def start(self, seeds: list[int], episodes: list[int]) -> None:
        """Start every worker (they import torch and build their environments) and record where."""
        starting = {k: self._start(k, [seeds[e] for e in self.groups[k]], episodes) for k in range(self.n)}
        for k, ref in starting.items():
            self.placement[k] = {**self.ray.get(ref), "seeds": [seeds[e] for e in self.groups[k]]}
        self.write_placement()

    def submit(self, k: int, weights: Any, clip: bool) -> Any:
        """Ask worker ``k`` for one segment's gradients with ``weights``."""
        return self.actors[k].gradients.remote(weights, clip)

    def stop(self, k: int, cause: str) -> RunStoppedError:
        return self.loop.stopped(f"Ray worker {k} was lost ({cause}) after {self.restarts[k]} restart(s)",
                                 " --backend ray")

    def lost(self, k: int, err: Exception) -> None:
        """Worker ``k`` died: reseed its actor once Ray has restarted it, or stop the run."""
        from ray.exceptions import ActorUnavailableError, RayActorError

        cause = str(err).strip().splitlines()[0][:160] if str(err).strip() else type(err).__name__
        if self.restarts[k] >= self.max_restarts:
            raise self.stop(k, cause)
        self.restarts[k] += 1
        seeds = restart_seeds(self.run.seed, k, self.restarts[k], len(self.groups[k]))
        deadline = time.monotonic() + RESTART_TIMEOUT_S
        while True:
            try:
                info = self.ray.get(self._start(k, seeds, self.loop.progress.episodes))
                break
            except ActorUnavailableError:  # still restarting
                if time.monotonic() > deadline:
                    raise self.stop(k, f"not restarted within {RESTART_TIMEOUT_S:g} s") from None
                time.sleep(0.2)
            except RayActorError as again:  # died for good (no CPU left for it, or its restarts spent)
                raise self.stop(k, str(again).strip().splitlines()[0][:160]) from None
        self.placement[k] = {**info, "seeds": seeds}
        self.write_placement()
        loop = self.loop
        loop.restarts.record(k, "worker process or node lost", seeds[0], self.restarts[k],
                             self.max_restarts, loop.frames, what="Ray worker")
        loop.logger.scalars(loop.frames, loop.updates, {"charts/worker_restarts": float(loop.restarts.total)})

    def result(self, k: int, ref: Any, weights: Any, clip: bool) -> tuple[Any, ...] | Any:
        """Worker ``k``'s result of ``ref``; a new task's ref in its place where it was lost."""
        from ray.exceptions import RayActorError, RayTaskError

        try:
            return self.ray.get(ref)
        except RayActorError as err:
            self.lost(k, err)
            return _Resubmitted(self.submit(k, weights, clip))
        except RayTaskError as err:
            raise RuntimeError(f"Ray worker {k} failed:\n{err}") from None

    def release(self) -> None:
        from ray.util.placement_group import remove_placement_group

        for actor in self.actors:
            self.ray.kill(actor, no_restart=True)
        remove_placement_group(self.reservation)


class _Resubmitted:
    """A lost worker's task, sent again to its restarted actor."""

    def __init__(self, ref: Any) -> None:
        self.ref = ref


class _Driver:
    """The learner on the driver: applies the workers' gradients and publishes the weights."""

    def __init__(self, ray: Any, learner: Learner, loop: RunLoop, workers: _Workers) -> None:
        self.ray, self.learner, self.loop, self.workers = ray, learner, loop, workers
        self.timing = {"learner_s": 0.0, "put_s": 0.0}
        self.weights = self.publish()

    def publish(self) -> Any:
        t0 = time.perf_counter()
        ref = self.ray.put(flat_parameters(self.learner.model))
        self.timing["put_s"] += time.perf_counter() - t0
        self.weights = ref
        return ref

    def apply(self, grads: np.ndarray, clip: bool) -> float:
        t0 = time.perf_counter()
        norm = self.learner.apply(flat_gradients(self.learner.model, grads), clip=clip)
        self.timing["learner_s"] += time.perf_counter() - t0
        return norm

    def record(self, result: tuple[Any, ...]) -> dict[str, float]:
        """A worker's frames and episodes into the loop; its scalars."""
        _, parts, finished, n, interruptions = result
        self.loop.collected(n, finished)
        if self.learner.config.uses_options:
            parts = {**parts, "charts/interruptions": interruptions}
        return dict(parts)

    def sync_step(self) -> None:
        """A2C: every worker's segment with the same weights, their gradients averaged (weighted
        by environments), clipped and applied as one update."""
        workers = self.workers
        pending = {workers.submit(k, self.weights, False): k for k in range(workers.n)}
        results: dict[int, tuple[Any, ...]] = {}
        while pending:
            ready, _ = self.ray.wait(list(pending), num_returns=len(pending), timeout=WAIT_S)
            for ref in ready:
                k = pending.pop(ref)
                got = workers.result(k, ref, self.weights, False)
                if isinstance(got, _Resubmitted):
                    pending[got.ref] = k
                else:
                    results[k] = got
        total = sum(workers.envs(k) for k in results)
        grads = sum((workers.envs(k) / total) * results[k][0] for k in sorted(results))
        norm = self.apply(np.asarray(grads, dtype=np.float32), clip=True)
        parts_list = [self.record(results[k]) for k in sorted(results)]
        self.publish()
        self.loop.updated(lambda: {
            **{name: float(np.mean([p[name] for p in parts_list])) for name in parts_list[0]},
            "losses/grad_norm": norm})

    def async_step(self, pending: dict[Any, int]) -> None:
        """A3C: apply each worker's (clipped) gradients as they arrive; its next task carries
        the new weights."""
        ready, _ = self.ray.wait(list(pending), num_returns=1, timeout=WAIT_S)
        for ref in ready:
            k = pending.pop(ref)
            got = self.workers.result(k, ref, self.weights, True)
            if isinstance(got, _Resubmitted):
                pending[got.ref] = k
                continue
            self.apply(got[0], clip=False)  # clipped by the worker, as in the local A3C
            parts = self.record(got)
            pending[self.workers.submit(k, self.publish(), True)] = k
            self.loop.updated(parts)
            if self.loop.progress.done():
                break


def train_ray(
    agent: DeepActorCriticConfig,
    run: RunConfig,
    folder: RunFolder,
    *,
    resume: dict[str, Any] | None = None,
    backend: Backend | None = None,
    actors: int | None = None,
    show_progress: bool = True,
    tensorboard: bool = True,
    max_restarts: int = MAX_RESTARTS,
) -> dict[str, Any]:
    """Train on the open Ray session until the run's stop rule holds (see the module docstring).

    Args:
        agent: The agent's config.
        run: The run's config: ``mode`` async (A3C: ``workers`` actors of one environment) or
            sync (A2C: ``workers`` environments over ``actors`` actors).
        folder: The run folder.
        resume: A loaded checkpoint to continue from.
        backend: Recorded in ``workers.json``.
        actors: Sync mode: rollout actors (default: ``min(workers, cluster CPUs)``).
        show_progress: Draw the progress bar.
        tensorboard: Write TensorBoard event files.
        max_restarts: Restarts of one lost worker before the run stops instead.

    Returns:
        Final counters: ``frames``, ``updates``, ``episodes``, ``fps``, ``restarts`` (per
        worker), and the learner's timings: ``learner_s_per_update`` (applying gradients),
        ``put_s_per_update`` (sending the weights), ``updates_per_s``.

    Raises:
        RuntimeError: a worker raised (its remote traceback is in the message).
        RunStoppedError: a worker was lost more than ``max_restarts`` times (a checkpoint was
            written; the message says how to resume).
    """
    ray = require_ray()
    if run.device != "cpu":
        raise ConfigError(f"device {run.device!r}: on --backend ray the learner and the rollout workers "
                          "run on CPUs; drop --device")
    torch.set_num_threads(1)
    loop = RunLoop(agent, run, folder, resume, show_progress=show_progress, tensorboard=tensorboard)
    torch.manual_seed(run.seed)
    model = build_network(agent, *network_spec(run, options=agent.uses_options, features=agent.uses_features))
    if resume is None and run.init:
        init_weights(model, agent, run)
    optimizer = make_optimizer(list(model.parameters()), agent, run)
    if resume is not None:
        load_weights(model, resume, folder)
        optimizer.load_state_dict(resume["optimizer"])
    workers = _Workers(ray, agent, run, loop, backend, actors, max_restarts)
    try:  # workers start (import torch, build environments) before the clock of frames/s starts
        workers.start(env_seeds(run.seed, run.workers, loop.start_frames), loop.start_episodes)
        loop.open(lambda: {"model": model.state_dict(), "optimizer": optimizer.state_dict()})
    except BaseException:
        workers.release()
        loop.close()
        raise
    start_updates, started = loop.updates, time.perf_counter()
    driver = _Driver(ray, Learner(agent, model, optimizer), loop, workers)
    if run.mode == "sync":
        step = driver.sync_step
    else:
        pending = {workers.submit(k, driver.weights, True): k for k in range(workers.n)}

        def step() -> None:
            driver.async_step(pending)

    loop.run_until_done(step, cleanup=workers.release)
    elapsed, done = time.perf_counter() - started, max(1, loop.updates - start_updates)
    return loop.result(
        restarts=workers.restarts, actors=workers.n,
        learner_s_per_update=driver.timing["learner_s"] / done,
        put_s_per_update=driver.timing["put_s"] / done,
        updates_per_s=(loop.updates - start_updates) / elapsed if elapsed > 0 else 0.0)
