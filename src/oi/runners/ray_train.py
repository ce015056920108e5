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
from oi.agents.deep.learner import clip_gradients, make_optimizer, segment_loss
from oi.agents.deep.network import build_network
from oi.errors import ConfigError
from oi.runners.async_ import MAX_RESTARTS, restart_seeds
from oi.runners.checkpoint import save_checkpoint
from oi.runners.envs import EnvBatch, env_seeds, network_spec
from oi.runners.metrics import RunLogger
from oi.runners.progress import Progress, RestartLog, RunStoppedError
from oi.runners.ray_cluster import Backend, require_ray
from oi.runners.rollout import SegmentCollector
from oi.runners.run_folder import CheckpointClock, RunFolder, config_document, init_weights, load_weights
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


def set_flat_gradients(model: nn.Module, flat: np.ndarray) -> None:
    """Set ``model``'s ``.grad`` from one vector in :func:`flat_parameters`' order."""
    vector = torch.from_numpy(np.array(flat, dtype=np.float32, copy=True))
    offset = 0
    for p in model.parameters():
        n = p.numel()
        p.grad = vector[offset:offset + n].view_as(p).clone()
        offset += n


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
        loss, parts = segment_loss(self.agent, self.net, batch)
        self.net.zero_grad(set_to_none=True)
        loss.backward()
        if clip:
            parts["losses/grad_norm"] = clip_gradients(self.net, self.agent.max_grad_norm)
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
    from ray.exceptions import ActorUnavailableError, RayActorError, RayTaskError

    if run.device != "cpu":
        raise ConfigError(f"device {run.device!r}: on --backend ray the learner and the rollout workers "
                          "run on CPUs; drop --device")
    torch.set_num_threads(1)
    spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
    torch.manual_seed(run.seed)
    model = build_network(agent, *spec)
    if resume is None and run.init:
        init_weights(model, agent, run)
    optimizer = make_optimizer(list(model.parameters()), agent, run)
    frames, updates, episodes0 = 0, 0, [0] * run.workers
    if resume is not None:
        load_weights(model, resume, folder)
        optimizer.load_state_dict(resume["optimizer"])
        counters = resume["counters"]
        frames, updates, episodes0 = counters["frames"], counters["updates"], list(counters["episodes"])
    synchronous = run.mode == "sync"
    cluster_cpus = int(ray.cluster_resources().get("CPU", 1))
    n_actors = (min(run.workers, actors or max(1, cluster_cpus))) if synchronous else run.workers
    groups = split_environments(run.workers, n_actors) if synchronous else [[i] for i in range(run.workers)]
    share = actor_cpus(_node_cpus(ray), n_actors)  # before any actor: refused in one line
    reservation = reserve_workers(ray, n_actors, share)
    from ray.util.placement_group import remove_placement_group
    from ray.util.scheduling_strategies import PlacementGroupSchedulingStrategy

    remote_class = ray.remote(RolloutWorker)
    seeds = env_seeds(run.seed, run.workers, frames)
    workers = [remote_class.options(
        num_cpus=share, max_restarts=max_restarts, max_task_retries=0,
        scheduling_strategy=PlacementGroupSchedulingStrategy(reservation, placement_group_bundle_index=k),
    ).remote(agent.to_dict(), run.to_dict(), group) for k, group in enumerate(groups)]
    placement: list[dict[str, Any]] = [{} for _ in groups]
    restart_count = [0] * n_actors
    where = {"backend": "ray", "address": backend.address if backend else None,
             "mode": "A2C, remote environment workers" if synchronous else "A3C",
             "actors": n_actors, "cpus_per_actor": share, "ray_version": ray.__version__}

    def write_placement() -> None:
        write_json(folder.path / "workers.json", {**where, "workers": [
            {"worker": k, "environments": groups[k], "restarts": restart_count[k], **placement[k]}
            for k in range(n_actors)]})

    def start(k: int, worker_seeds: list[int], episodes: list[int]) -> Any:
        return workers[k].start.remote(worker_seeds, [episodes[e] for e in groups[k]])

    def release() -> None:
        for worker in workers:
            ray.kill(worker, no_restart=True)
        remove_placement_group(reservation)

    try:
        # Workers start (import torch, build environments) before the clock of frames/s starts.
        starting = {k: start(k, [seeds[e] for e in groups[k]], episodes0) for k in range(n_actors)}
        for k, ref in starting.items():
            placement[k] = {**ray.get(ref), "seeds": [seeds[e] for e in groups[k]]}
        write_placement()
        logger = RunLogger(folder.path, resume_frames=frames if resume is not None else None,
                           tensorboard=tensorboard)
    except BaseException:
        release()
        raise
    progress = Progress(run, frames, episodes0, show=show_progress)
    restarts = RestartLog(folder, progress)
    document = config_document(agent, run)
    clock = CheckpointClock(run, updates)

    def checkpoint() -> None:
        save_checkpoint(folder.checkpoint, agent=agent.agent, config=document, model=model.state_dict(),
                        optimizer=optimizer.state_dict(),
                        counters={"frames": progress.frames, "updates": updates,
                                  "episodes": list(progress.episodes)})

    def stop(k: int, cause: str) -> RunStoppedError:
        checkpoint()
        return RunStoppedError(
            f"Ray worker {k} was lost ({cause}) after {restart_count[k]} restart(s); stopped at frame "
            f"{progress.frames} with a checkpoint: continue with `oi train exploration --resume "
            f"{folder.path} --backend ray`")

    def lost(k: int, err: Exception) -> None:
        """Worker ``k`` died: reseed its actor once Ray has restarted it, or stop the run."""
        cause = str(err).strip().splitlines()[0][:160] if str(err).strip() else type(err).__name__
        if restart_count[k] >= max_restarts:
            raise stop(k, cause)
        restart_count[k] += 1
        new_seeds = restart_seeds(run.seed, k, restart_count[k], len(groups[k]))
        deadline = time.monotonic() + RESTART_TIMEOUT_S
        while True:
            try:
                info = ray.get(start(k, new_seeds, progress.episodes))
                break
            except ActorUnavailableError:  # still restarting
                if time.monotonic() > deadline:
                    raise stop(k, f"not restarted within {RESTART_TIMEOUT_S:g} s") from None
                time.sleep(0.2)
            except RayActorError as again:  # died for good (no CPU left for it, or its restarts spent)
                raise stop(k, str(again).strip().splitlines()[0][:160]) from None
        placement[k] = {**info, "seeds": new_seeds}
        write_placement()
        restarts.record(k, "worker process or node lost", new_seeds[0], restart_count[k], max_restarts,
                        progress.frames, what="Ray worker")
        logger.scalars(progress.frames, updates, {"charts/worker_restarts": float(restarts.total)})

    timing = {"learner_s": 0.0, "put_s": 0.0}

    def publish() -> Any:
        t0 = time.perf_counter()
        ref = ray.put(flat_parameters(model))
        timing["put_s"] += time.perf_counter() - t0
        return ref

    def apply(grads: np.ndarray, clip: bool) -> float:
        t0 = time.perf_counter()
        set_flat_gradients(model, grads)
        norm = clip_gradients(model, agent.max_grad_norm) if clip else float("nan")
        optimizer.step()
        timing["learner_s"] += time.perf_counter() - t0
        return norm

    def record(result: tuple[Any, ...]) -> dict[str, float]:
        _, parts, finished, n, interruptions = result
        progress.add_frames(n)
        for episode in finished:
            logger.episode(progress.frames, episode)
            progress.add_episode(episode)
        if agent.uses_options:
            parts = {**parts, "charts/interruptions": interruptions}
        return dict(parts)

    start_updates, started = updates, time.perf_counter()
    weights = publish()
    try:
        if synchronous:
            while not progress.done():
                pending = {workers[k].gradients.remote(weights, False): k for k in range(n_actors)}
                results: dict[int, tuple[Any, ...]] = {}
                while pending:
                    ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=WAIT_S)
                    for ref in ready:
                        k = pending.pop(ref)
                        try:
                            results[k] = ray.get(ref)
                        except RayActorError as err:
                            lost(k, err)
                            pending[workers[k].gradients.remote(weights, False)] = k
                        except RayTaskError as err:
                            raise RuntimeError(f"Ray worker {k} failed:\n{err}") from None
                total = sum(len(groups[k]) for k in results)
                grads = sum((len(groups[k]) / total) * results[k][0] for k in sorted(results))
                norm = apply(np.asarray(grads, dtype=np.float32), clip=True)
                updates += 1
                parts_list = [record(results[k]) for k in sorted(results)]
                weights = publish()
                if updates % run.log_every == 0:
                    parts = {name: float(np.mean([p[name] for p in parts_list])) for name in parts_list[0]}
                    parts["losses/grad_norm"] = norm
                    parts["charts/fps"] = progress.fps
                    logger.scalars(progress.frames, updates, parts)
                    progress.refresh()
                if clock.due(updates):
                    checkpoint()
                    clock.reset(updates)
        else:
            pending = {workers[k].gradients.remote(weights, True): k for k in range(n_actors)}
            while not progress.done():
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=WAIT_S)
                for ref in ready:
                    k = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except RayActorError as err:
                        lost(k, err)
                        pending[workers[k].gradients.remote(weights, True)] = k
                        continue
                    except RayTaskError as err:
                        raise RuntimeError(f"Ray worker {k} failed:\n{err}") from None
                    apply(result[0], clip=False)  # clipped by the worker, as in the local A3C
                    updates += 1
                    parts = record(result)
                    weights = publish()
                    pending[workers[k].gradients.remote(weights, True)] = k
                    if updates % run.log_every == 0:
                        parts["charts/fps"] = progress.fps
                        logger.scalars(progress.frames, updates, parts)
                        progress.refresh()
                    if clock.due(updates):
                        checkpoint()
                        clock.reset(updates)
                    if progress.done():
                        break
        checkpoint()
    finally:
        release()
        progress.close()
        logger.close()
    elapsed = time.perf_counter() - started
    done = max(1, updates - start_updates)
    return {
        "frames": progress.frames,
        "updates": updates,
        "episodes": progress.episodes,
        "fps": progress.fps,
        "restarts": restart_count,
        "actors": n_actors,
        "learner_s_per_update": timing["learner_s"] / done,
        "put_s_per_update": timing["put_s"] / done,
        "updates_per_s": (updates - start_updates) / elapsed if elapsed > 0 else 0.0,
    }
