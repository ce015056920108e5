"""Start or resume a training run in its run folder, with the A3C or the A2C runner, on this
machine or on a Ray cluster (:mod:`oi.runners.ray_train`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from oi.agents.deep.config import DeepActorCriticConfig, RunConfig, check_segment
from oi.errors import CheckpointError, ConfigError
from oi.runners.checkpoint import check_counters, load_checkpoint
from oi.runners.ray_cluster import Backend, current_backend
from oi.runners.run_folder import RunFolder, create_run_folder, open_run_folder


def check_device(run: RunConfig) -> None:
    """Reject a device this machine or this mode cannot use.

    Raises:
        ConfigError: CUDA requested without a GPU, or with the async runner (whose workers are
            CPU processes).
    """
    if run.device.startswith("cuda"):
        if not torch.cuda.is_available():
            raise ConfigError(f"device {run.device!r} requested but no CUDA GPU is available")
        if run.mode == "async":
            raise ConfigError(f"device {run.device!r} needs --mode sync; A3C workers run on the CPU")


def _dispatch(
    agent: DeepActorCriticConfig,
    run: RunConfig,
    folder: RunFolder,
    resume: dict[str, Any] | None,
    backend: Backend | None,
    **kwargs: Any,
) -> dict[str, Any]:
    check_device(run)
    backend = current_backend() if backend is None else backend
    if backend.is_ray:
        if run.envs_per_worker != 1:
            raise ConfigError(f"envs_per_worker {run.envs_per_worker} runs on this machine's "
                              "processes only; on Ray each actor steps one environment (leave it at 1)")
        from oi.runners.ray_cluster import ray_session
        from oi.runners.ray_train import train_ray

        with ray_session(backend):
            return train_ray(agent, run, folder, resume=resume, backend=backend, **kwargs)
    kwargs.pop("actors", None)
    if run.mode == "sync":
        from oi.runners.sync import train_sync

        return train_sync(agent, run, folder, resume=resume, **kwargs)
    from oi.runners.async_ import train_async

    return train_async(agent, run, folder, resume=resume, **kwargs)


def train(
    agent: DeepActorCriticConfig, run: RunConfig, out: str | Path, *, backend: Backend | None = None,
    **kwargs: Any,
) -> tuple[RunFolder, dict[str, Any]]:
    """Train a new run under ``out``; returns its folder and final counters.

    Args:
        agent: The agent's config.
        run: The run's config (``mode``: A3C or A2C).
        out: Parent folder of the run folder.
        backend: This machine's processes, or Ray actors (:func:`oi.runners.ray_train.train_ray`);
            None: the current backend (:func:`oi.runners.ray_cluster.current_backend`).
        **kwargs: To the runner (``show_progress``, ``tensorboard``; Ray: ``actors``).
    """
    check_device(run)
    check_segment(agent, run)
    from oi.runners.envs import network_spec

    # a bad env, map or options fail before a folder
    spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
    if agent.uses_features and not spec.n_features:
        raise ConfigError(f"heads 'scored' score options by their features, and the options "
                          f"{run.options!r} do not describe themselves; choose options with features "
                          "(planners, planners-ranked, targets-K) or heads 'per_option'")
    if run.init:  # a bad init fails before a folder
        from oi.agents.deep.network import build_network
        from oi.runners.run_folder import init_weights

        init_weights(build_network(agent, *spec), agent, run)
    folder = create_run_folder(out, agent, run)
    return folder, _dispatch(agent, run, folder, None, backend, **kwargs)


def resume(
    path: str | Path, *, expected_agent: str | None = None, backend: Backend | None = None,
    trust_code: bool = False, **kwargs: Any,
) -> tuple[RunFolder, dict[str, Any]]:
    """Continue a run from its last checkpoint (what was done after it is lost and redone).

    A run may resume on another backend than it started on (a run started on a cluster whose
    driver was killed resumes there, or here).

    Args:
        path: The run folder.
        expected_agent: If given, the agent the run must hold.
        backend: As for :func:`train`.
        trust_code: Allow the folder's config.json to name modules to import (its own options
            factory or environment module; :mod:`oi.runners.trust`).

    Raises:
        CheckpointError: no run or checkpoint there, or one of another agent.
        UntrustedCodeError: the folder names a module to import and ``trust_code`` is false.
    """
    folder, agent, run = open_run_folder(path, trust_code=trust_code)
    if expected_agent is not None and agent.agent != expected_agent:
        raise CheckpointError(f"run {str(path)!r} trains agent {agent.agent!r}; expected {expected_agent!r}")
    state = load_checkpoint(folder.checkpoint, expected_agent=agent.agent)
    check_counters(state["counters"], f"checkpoint {str(folder.checkpoint)!r}", run.workers)
    check_segment(agent, run)
    check_resumable(agent, run, folder, state)
    return folder, _dispatch(agent, run, folder, state, backend, **kwargs)


def check_resumable(agent: DeepActorCriticConfig, run: RunConfig, folder: RunFolder,
                    state: dict[str, Any]) -> None:
    """Load a checkpoint's weights, optimiser state and generator into a network of the run
    once, here, before any worker starts: a checkpoint that does not fit is refused in one line.

    Raises:
        CheckpointError: naming the checkpoint and what does not fit.
    """
    from oi.agents.deep.learner import make_optimizer
    from oi.agents.deep.network import build_network
    from oi.runners.envs import network_spec
    from oi.runners.run_folder import load_weights

    model = build_network(agent, *network_spec(run, options=agent.uses_options,
                                               features=agent.uses_features))
    load_weights(model, state, folder)
    optimizer = make_optimizer(list(model.parameters()), agent, run)
    where = f"checkpoint {str(folder.checkpoint)!r}"
    try:
        optimizer.load_state_dict(state["optimizer"])
    except (ValueError, KeyError, TypeError, RuntimeError, IndexError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise CheckpointError(f"{where}: its optimiser state does not fit the network: {first}") from None
    if "generator" in state:
        try:
            torch.Generator().set_state(state["generator"])
        except (RuntimeError, TypeError) as err:
            raise CheckpointError(f"{where}: 'generator' is not a generator's state: {err}") from None
