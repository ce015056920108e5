"""Asynchronous A3C (Mnih et al. 2016), as the paper trains (Sec. IV-B): 16 parallel workers.

Each worker is a real process (``torch.multiprocessing``, fork) with its own environment and a
local copy of the network. Per segment of ``rollout_steps`` steps it copies the shared parameters,
acts, computes Algorithm 1's losses on its segment, and applies its gradients to the shared
parameters with a fused Adam whose moment estimates also live in shared memory, without locks
(Hogwild). Each worker runs on one torch thread, so 16 of them do not oversubscribe the cores.
With ``RunConfig.envs_per_worker`` k > 1, ``workers / k`` processes each step k of the
environments together (one batched acting pass per step) and apply one update from their k
segments: fewer, larger updates, a named setting (k = 1 is the paper's A3C).

Processes::

    main         progress bar, TensorBoard and CSV, checkpoints (reads what the supervisor forwards)
    supervisor   forked before main starts any thread; forks the workers, forwards their reports,
                 and restarts a worker that dies (SIGKILL, out of memory, ...)
    workers      act, compute gradients, step the shared Adam

A lost worker is restarted with seeds drawn from the master seed, the worker's index and its
restart count (:func:`restart_seed`); it continues its episode count, and the restart is printed
(one line) and logged to ``restarts.csv``. A worker lost more than ``max_restarts`` times, or a
lost supervisor, stops the run with a checkpoint and one line saying how to resume it.

Nothing that a killed process could hold is shared with a lock: each worker counts its own frames,
updates and episodes in its own slot of a shared array, and reports through its own pipe. (A
worker killed while holding the lock of a shared counter or queue would block every other
worker for good.) Runs are not bitwise reproducible (the workers race, by design).
"""

from __future__ import annotations

import math
import os
import time
import traceback
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np
import torch
import torch.multiprocessing as mp
from torch import nn

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import DeepActorCriticConfig, RunConfig
from oi.agents.deep.learner import Learner, make_optimizer
from oi.agents.deep.network import build_network
from oi.errors import OIError
from oi.runners.envs import EnvBatch, env_seeds, network_spec
from oi.runners.loop import RunLoop, ordered_scalars
from oi.runners.progress import RunStoppedError, describe_exit
from oi.runners.rollout import SegmentCollector
from oi.runners.run_folder import RunFolder, init_weights, load_weights
from oi.utils.workers import init_worker

#: Seconds the main process waits for the workers to stop before terminating them.
JOIN_TIMEOUT_S = 30.0
#: Restarts of one worker before the run stops instead (Ray's actors count the same way).
MAX_RESTARTS = 3
#: Seconds between the supervisor's checks while nothing happens.
POLL_S = 0.2


def restart_seeds(master_seed: int, worker: int, restart: int, n: int = 1) -> list[int]:
    """Reset seeds of the ``n`` environments of a worker's ``restart``-th restart: a pure
    function of the master seed, the worker's index and the restart count (so every draw still
    flows from the logged seed)."""
    seq = np.random.SeedSequence([master_seed, 0x5E57A27, worker, restart])
    return [int(s.generate_state(1)[0] & 0x7FFFFFFF) for s in seq.spawn(n)]


def restart_seed(master_seed: int, worker: int, restart: int) -> int:
    """The seed of a one-environment worker's ``restart``-th restart (:func:`restart_seeds`)."""
    return restart_seeds(master_seed, worker, restart)[0]


def shared_optimizer(
    model: nn.Module, config: DeepActorCriticConfig, run: RunConfig,
    state: dict[str, Any] | None = None,
) -> torch.optim.Adam:
    """A fused Adam over ``model``'s (shared) parameters with its state in shared memory, with
    the settings of one A3C worker's update (:func:`oi.agents.deep.config.effective_optimizer`).

    The state is created by one step with zero gradients (which leaves the parameters unchanged,
    Adam's update being ``m / (√v + ε) = 0``), or loaded from ``state``; then every state tensor
    is moved to shared memory so the workers' steps update one set of moments.
    """
    optimizer = make_optimizer(list(model.parameters()), config, run)
    if state is not None:
        optimizer.load_state_dict(state)
    else:
        for p in model.parameters():
            p.grad = torch.zeros_like(p)
        optimizer.step()
        optimizer.zero_grad(set_to_none=True)
        for s in optimizer.state.values():
            s["step"].zero_()
    for s in optimizer.state.values():
        for value in s.values():
            if isinstance(value, torch.Tensor):
                value.share_memory_()
    return optimizer


class _Counters:
    """Per-worker counters in shared memory, one writer per slot, no locks; and the stop flag."""

    def __init__(self, ctx: Any, workers: int, episodes: list[int]) -> None:
        self.frames = ctx.Array("q", workers, lock=False)
        self.updates = ctx.Array("q", workers, lock=False)
        self.episodes = ctx.Array("q", list(episodes), lock=False)
        self.stop = ctx.Value("b", 0, lock=False)

    def total_frames(self) -> int:
        return int(sum(self.frames))

    def total_updates(self) -> int:
        return int(sum(self.updates))


def _worker(
    index: int,
    agent: DeepActorCriticConfig,
    run: RunConfig,
    shared_model: nn.Module,
    optimizer: torch.optim.Optimizer,
    counters: _Counters,
    report: Connection,
    seeds: list[int],
    base: tuple[int, int],
    supervisor: int,
) -> None:
    """One A3C worker: act on its environments (``run.envs_per_worker`` of them, reset with
    ``seeds``), push gradients to the shared parameters."""
    init_worker(supervisor)  # dies with the supervisor, ignores Ctrl-C (the main process owns it)
    try:
        torch.set_num_threads(1)
        torch.manual_seed(seeds[0])
        first = index * run.envs_per_worker  # the index of its first environment
        episodes_done = [int(counters.episodes[first + i]) for i in range(len(seeds))]
        env = EnvBatch(run, seeds, options=agent.uses_options, features=agent.uses_features,
                       worker_offset=first, episodes_done=episodes_done)
        local = build_network(agent, env.n_choices, env.observation_shape, env.n_features)
        generator = torch.Generator().manual_seed(seeds[0])
        actor = Actor(agent, len(seeds), generator, episodes_done=episodes_done)
        collector = SegmentCollector(agent, env, actor)
        learner = Learner(agent, local, optimizer, params=list(shared_model.parameters()))
        base_frames, base_updates = base
        while not counters.stop.value:
            learner.pull()
            batch, finished = collector.collect(local)
            parts = learner.update(batch)
            counters.frames[index] += agent.rollout_steps * len(seeds)
            counters.updates[index] += 1
            now = base_frames + counters.total_frames()
            update = base_updates + counters.total_updates()
            for episode in finished:
                counters.episodes[episode.worker] = episode.episode
                report.send(("episode", now, episode))
            if update % run.log_every == 0:
                if agent.uses_options:
                    parts["charts/interruptions"] = float(actor.interruptions.sum())
                report.send(("update", now, update, parts))
    except (BrokenPipeError, EOFError):  # the supervisor is gone: nothing to report to
        pass
    except OIError as err:  # a refusal or a divergence: the user's one line, not a traceback
        report.send(("error", index, traceback.format_exc(), err))
    except Exception:
        report.send(("error", index, traceback.format_exc()))


class _Supervisor:
    """Forks the workers, forwards their reports to the main process, restarts lost ones."""

    def __init__(self, agent: DeepActorCriticConfig, run: RunConfig, model: nn.Module,
                 optimizer: torch.optim.Optimizer, counters: _Counters, out: Connection,
                 base: tuple[int, int], max_restarts: int) -> None:
        self.agent, self.run, self.model, self.optimizer = agent, run, model, optimizer
        self.counters, self.out, self.base, self.max_restarts = counters, out, base, max_restarts
        self.ctx = mp.get_context("fork")
        self.processes: dict[int, Any] = {}
        self.pipes: dict[int, Connection] = {}
        self.restarts = [0] * run.update_processes
        self.finished: set[int] = set()  # workers that reported an error or ran out of restarts

    def start(self, index: int, seeds: list[int]) -> None:
        receive, send = self.ctx.Pipe(duplex=False)
        process = self.ctx.Process(
            target=_worker,
            args=(index, self.agent, self.run, self.model, self.optimizer, self.counters, send,
                  seeds, self.base, os.getpid()),
            daemon=True,
        )
        process.start()
        send.close()  # this end lives in the worker only, so its death reads as EOF here
        self.processes[index], self.pipes[index] = process, receive

    def drain(self, index: int) -> bool:
        """Forward what worker ``index`` sent; False once its pipe is closed (it exited)."""
        pipe = self.pipes[index]
        try:
            while pipe.poll():
                message = pipe.recv()
                if message[0] == "error":
                    self.finished.add(index)
                self.out.send(message)
        except (EOFError, OSError):
            return False
        except Exception:  # a message cut short by the worker's death cannot be unpickled
            return False
        return True

    def lost(self, index: int) -> None:
        """Worker ``index`` exited without being asked: restart it, or give up on it."""
        process = self.processes[index]
        process.join(timeout=1.0)
        if process.is_alive():  # its pipe broke while it lives: it cannot report, so replace it
            process.kill()
            process.join(timeout=1.0)
        self.pipes[index].close()
        how = describe_exit(process.exitcode)
        frames = self.base[0] + self.counters.total_frames()
        if index in self.finished:
            return
        if self.restarts[index] >= self.max_restarts:
            self.finished.add(index)
            self.out.send(("lost", index, how, self.restarts[index], frames))
            return
        self.restarts[index] += 1
        seeds = restart_seeds(self.run.seed, index, self.restarts[index], self.run.envs_per_worker)
        self.start(index, seeds)
        self.out.send(("restart", index, how, seeds[0], self.restarts[index], frames))

    def serve(self, seeds: list[int], main: int) -> None:
        k = self.run.envs_per_worker
        for index in range(self.run.update_processes):
            self.start(index, seeds[index * k:(index + 1) * k])
        while not self.counters.stop.value and os.getppid() == main:
            waiting = {self.pipes[i]: i for i in self.processes if i not in self.finished}
            ready = wait(list(waiting), timeout=POLL_S)
            for pipe in ready:
                index = waiting[pipe]  # type: ignore[index]
                if not self.drain(index) and not self.counters.stop.value:
                    self.lost(index)
        self.stop()

    def stop(self) -> None:
        self.counters.stop.value = 1
        deadline = time.monotonic() + JOIN_TIMEOUT_S / 2
        for index, process in self.processes.items():
            while process.is_alive() and time.monotonic() < deadline:
                self.drain(index)
                process.join(timeout=0.05)
            if process.is_alive():
                process.terminate()
            self.drain(index)


def _supervise(agent: DeepActorCriticConfig, run: RunConfig, model: nn.Module,
               optimizer: torch.optim.Optimizer, counters: _Counters, out: Connection,
               seeds: list[int], base: tuple[int, int], max_restarts: int, main: int) -> None:
    init_worker(main)  # dies with the main process, ignores Ctrl-C
    supervisor = _Supervisor(agent, run, model, optimizer, counters, out, base, max_restarts)
    try:
        supervisor.serve(seeds, main)
    except (BrokenPipeError, EOFError):  # the main process is gone
        supervisor.stop()


def train_async(
    agent: DeepActorCriticConfig,
    run: RunConfig,
    folder: RunFolder,
    *,
    resume: dict[str, Any] | None = None,
    show_progress: bool = True,
    tensorboard: bool = True,
    max_restarts: int = MAX_RESTARTS,
) -> dict[str, Any]:
    """Train with A3C workers until the run's stop rule holds.

    The workers apply :meth:`oi.agents.deep.learner.Learner.update` to the shared network;
    this process forwards their reports to :class:`oi.runners.loop.RunLoop`.

    Args:
        agent: The agent's config.
        run: The run's config (``workers / envs_per_worker`` processes, ``workers``
            environments; ``device`` must be the CPU).
        folder: The run folder.
        resume: A loaded checkpoint to continue from.
        show_progress: Draw the progress bar.
        tensorboard: Write TensorBoard event files.
        max_restarts: Restarts of one lost worker before the run stops instead.

    Returns:
        Final counters: ``frames``, ``updates``, ``episodes`` (per worker), ``fps``,
        ``restarts`` (per worker process), ``running_fps`` (frames per second once every worker had
        applied its first update, to the stop: ``fps`` without the workers' start; NaN where
        the run stopped before).

    Raises:
        RuntimeError: a worker failed (its traceback is in the message).
        RunStoppedError: a worker was lost more than ``max_restarts`` times, or the supervisor was
            lost; a checkpoint was written first, and the message says how to resume.
    """
    torch.set_num_threads(1)
    loop = RunLoop(agent, run, folder, resume, show_progress=show_progress, tensorboard=tensorboard)
    # A bad environment, map or option set fails here, not in 16 workers.
    spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
    torch.manual_seed(run.seed)
    model = build_network(agent, *spec)
    if resume is None and run.init:
        init_weights(model, agent, run)
    if resume is not None:
        load_weights(model, resume, folder)
    model.share_memory()
    optimizer = shared_optimizer(model, agent, run, resume["optimizer"] if resume else None)
    ctx = mp.get_context("fork")
    counters = _Counters(ctx, run.workers, loop.start_episodes)
    base = (loop.start_frames, loop.updates)
    supervisor, reports = _fork_supervisor(ctx, agent, run, model, optimizer, counters, base, max_restarts)
    loop.open(lambda: {"model": model.state_dict(), "optimizer": optimizer.state_dict()})

    running: list[tuple[float, int]] = []  # (time, frames) once every worker has updated

    def count() -> None:
        loop.advance(base[0] + counters.total_frames(), base[1] + counters.total_updates())
        if not running and all(counters.updates[i] for i in range(run.update_processes)):
            running.append((time.perf_counter(), loop.frames))

    def stopped(reason: str) -> RunStoppedError:
        count()
        return loop.stopped(reason)

    def receive(timeout: float) -> bool:
        """Handle one report; False when none came within ``timeout``."""
        if not reports.poll(timeout):
            return False
        _handle(reports.recv(), loop, max_restarts, stopped)
        return True

    def step() -> None:
        try:
            receive(POLL_S)
        except EOFError:
            raise stopped(f"the A3C supervisor process was lost ({describe_exit(supervisor.exitcode)})") \
                from None
        count()
        loop.progress.refresh()
        loop.tick()

    def finish() -> None:
        if running:  # the rate's end: the stop rule held (the workers then finish their segment)
            count()
            running.append((time.perf_counter(), loop.frames))
        counters.stop.value = 1
        deadline = time.monotonic() + JOIN_TIMEOUT_S  # keep reading while the workers finish
        try:
            while time.monotonic() < deadline:
                if not receive(0.05) and not supervisor.is_alive():
                    break
        except (EOFError, RunStoppedError, RuntimeError):
            pass  # the run is done: a worker lost or failing now changes nothing
        count()

    def cleanup() -> None:
        counters.stop.value = 1
        supervisor.join(timeout=JOIN_TIMEOUT_S / 2 + 1.0)
        if supervisor.is_alive():
            supervisor.terminate()  # its workers die with it (PR_SET_PDEATHSIG)
            supervisor.join(timeout=1.0)
        reports.close()

    result = loop.run_until_done(step, finish=finish, cleanup=cleanup)
    return {**result, "restarts": loop.restarts.per_worker(run.update_processes),
            "running_fps": _running_fps(running)}


def _running_fps(marks: list[tuple[float, int]]) -> float:
    """Frames per second from the moment every worker had applied an update to the stop
    (NaN where the run stopped first): the rate without the workers' start."""
    if len(marks) < 2 or marks[-1][0] <= marks[0][0]:
        return math.nan
    (t0, f0), (t1, f1) = marks[0], marks[-1]
    return (f1 - f0) / (t1 - t0)


def _fork_supervisor(ctx: Any, agent: DeepActorCriticConfig, run: RunConfig, model: nn.Module,
                     optimizer: torch.optim.Optimizer, counters: _Counters, base: tuple[int, int],
                     max_restarts: int) -> tuple[Any, Connection]:
    """Start the supervisor process; returns it and the end of the pipe its reports come on.

    It is forked before this process starts any thread (TensorBoard, tqdm), and forks (and
    re-forks) the workers itself.
    """
    reports, out = ctx.Pipe(duplex=False)
    supervisor = ctx.Process(target=_supervise, args=(
        agent, run, model, optimizer, counters, out, env_seeds(run.seed, run.workers, base[0]), base,
        max_restarts, os.getpid()))
    supervisor.start()
    out.close()
    return supervisor, reports


def _handle(message: tuple[Any, ...], loop: RunLoop, max_restarts: int,
            stopped: Any) -> None:
    """One report of a worker, forwarded by the supervisor, into the run's logs."""
    kind = message[0]
    if kind == "episode":
        loop.episode(message[1], message[2])
    elif kind == "update":
        loop.logger.scalars(message[1], message[2],
                            ordered_scalars(message[3], loop.progress.fps_at(message[1])))
    elif kind == "restart":
        _, index, how, seed, count, at = message
        loop.restarts.record(index, how, seed, count, max_restarts, at)
        loop.logger.scalars(at, loop.updates, {"charts/worker_restarts": float(loop.restarts.total)})
    elif kind == "lost":
        _, index, how, count, _ = message
        raise stopped(f"A3C worker {index} was lost again ({how}) after {count} restart(s)")
    elif len(message) > 3 and isinstance(message[3], OIError):
        raise message[3]
    else:
        raise RuntimeError(f"A3C worker {message[1]} failed:\n{message[2]}")
