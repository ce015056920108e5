"""What one Four-Rooms command may ask for: memory, episodes, episode cap and worker processes.

Every limit is checked before any work starts, so a request that cannot fit is refused in one line
naming the value and the limit (instead of an allocation error after minutes, or a run that never
ends). The limits:

* :data:`MAX_RESULT_BYTES` (2 GiB): the estimated memory of a run's result arrays (episode
  statistics of every run, the learned tables kept for the diagnostics, and the copies the
  statistics make, and each run's task), see :func:`result_bytes`.
* :data:`MAX_EPISODES` (10^9): episodes in all, over runs, methods and sweep settings, on the
  compiled loops (about 10^5 episodes per second on 2 cores: ~3 hours).
* :data:`MAX_GYM_EPISODES` (10^7): episodes on the plain Gymnasium path (``train``, ``play``, the
  Gymnasium half of ``bench``; a few thousand episodes per second: ~1 hour).
* :data:`MAX_EPISODE_STEPS` (100,000): the episode cap; the agents' n-step buffers hold one
  option of at most this many steps.
* Worker processes: at most :data:`JOBS_PER_CORE` per usable core and no more than there are
  tasks (:func:`effective_jobs`); more is capped, not refused.

The deep and exploration commands have their own limits, checked the same way (before any
training, map or episode):

* :data:`MAX_FRAMES` (10^8, :data:`oi.agents.deep.config.MAX_FRAMES`): training frames of one
  command, all runs and agents together, counted at their worst (every episode at its step cap
  where the command stops by episodes), see :func:`check_frames`.
* :data:`MAX_EXPLORATION_STEPS` (10^8): steps of the exploration episodes one command runs
  (``oi explore``, ``oi eval``, the benchmarks, the experiments' evaluations), each counted at
  its step cap, see :func:`check_exploration_steps`.
"""

from __future__ import annotations

from oi.errors import ConfigError
from oi.utils.cores import default_jobs

#: Most memory the result arrays of one command may need (estimated up front).
MAX_RESULT_BYTES = 2 * 1024**3
#: Most episodes one command may run on the compiled loops.
MAX_EPISODES = 10**9
#: Most episodes one command may run on the plain Gymnasium path.
MAX_GYM_EPISODES = 10**7
#: Largest episode cap (``--max-steps``).
MAX_EPISODE_STEPS = 100_000
#: Worker processes per usable core at most (the work is CPU-bound).
JOBS_PER_CORE = 2
#: Most training frames of one deep command (the limit of one run, :mod:`oi.agents.deep.config`).
MAX_FRAMES = 10**8
#: Most steps of the exploration episodes one command runs, each counted at its step cap.
MAX_EXPLORATION_STEPS = 10**8

#: Bytes per (method, run, episode): the int64 statistics (3 per episode), the float copies the
#: table, curves and figures make of the lengths and durations, and a bootstrap resample.
BYTES_PER_EPISODE = 64
#: Bytes per (method, run) besides its episodes: the task sent to a worker, its seed, the reply.
BYTES_PER_RUN = 1024
#: Bytes per state of the arrays kept per run for the diagnostics (θ, ϑ, Q per option, V).
BYTES_PER_STATE_OPTION = 3 * 8


def _size(n: float) -> str:
    for unit, scale in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2)):
        if n >= scale:
            return f"{n / scale:,.1f} {unit}"
    return f"{n / 1024:,.1f} KiB"


def result_bytes(n_methods: int, runs: int, episodes: int, *, kept_methods: int = 0,
                 n_states: int = 0, n_options: int = 0) -> int:
    """Estimated memory of the results of ``n_methods x runs x episodes`` episodes, with the
    learned tables of ``kept_methods`` methods kept per run."""
    per_run_tables = n_states * (BYTES_PER_STATE_OPTION * n_options + 8)
    return (n_methods * runs * (episodes * BYTES_PER_EPISODE + BYTES_PER_RUN)
            + kept_methods * runs * per_run_tables)


def check_runs(n_methods: int, runs: int, episodes: int, *, settings: int = 1,
               kept_methods: int = 0, n_states: int = 0, n_options: int = 0) -> None:
    """Refuse a compiled-loop request beyond :data:`MAX_RESULT_BYTES` or :data:`MAX_EPISODES`.

    Args:
        n_methods: Methods run side by side (their results are held together).
        runs: ``--runs``.
        episodes: ``--episodes``.
        settings: Settings run one after the other (a sweep's grid points).
        kept_methods: Methods whose learned tables are kept per run.
        n_states: States of the problem.
        n_options: Options of the problem.

    Raises:
        ConfigError: naming the values and the limit.
    """
    total = settings * n_methods * runs * episodes
    what = f"--runs {runs} x --episodes {episodes}"
    if n_methods > 1:
        what += f" x {n_methods} methods"
    if settings > 1:
        what += f" x {settings} settings"
    if total > MAX_EPISODES:
        raise ConfigError(f"{what} is {total:,} episodes; the limit is {MAX_EPISODES:,} per "
                          "command (oi.experiments.budget.MAX_EPISODES); lower --runs or --episodes")
    need = result_bytes(n_methods, runs, episodes, kept_methods=kept_methods, n_states=n_states,
                        n_options=n_options)
    if need > MAX_RESULT_BYTES:
        raise ConfigError(f"{what} needs about {_size(need)} for its results; the limit is "
                          f"{_size(MAX_RESULT_BYTES)} (oi.experiments.budget.MAX_RESULT_BYTES); "
                          "lower --runs or --episodes")


def check_gym_episodes(episodes: int, flag: str = "--episodes") -> None:
    """Refuse more than :data:`MAX_GYM_EPISODES` episodes on the Gymnasium path."""
    if episodes > MAX_GYM_EPISODES:
        raise ConfigError(f"{flag} {episodes:,} is beyond the limit of {MAX_GYM_EPISODES:,} "
                          "episodes on the Gymnasium path (oi.experiments.budget.MAX_GYM_EPISODES)")


def check_episode_cap(max_steps: int) -> None:
    """Refuse an episode cap beyond :data:`MAX_EPISODE_STEPS`."""
    if max_steps > MAX_EPISODE_STEPS:
        raise ConfigError(f"--max-steps {max_steps:,} is beyond the limit of "
                          f"{MAX_EPISODE_STEPS:,} steps per episode "
                          "(oi.experiments.budget.MAX_EPISODE_STEPS)")


def effective_jobs(requested: int | None, tasks: int) -> int:
    """Worker processes for ``tasks`` tasks: ``requested`` (default: the usable cores), at most
    :data:`JOBS_PER_CORE` per usable core and at most one per task, at least 1."""
    cores = default_jobs()
    wanted = cores if requested is None else requested
    return max(1, min(wanted, tasks, JOBS_PER_CORE * cores))


def check_frames(frames: int, what: str, hint: str) -> None:
    """Refuse a deep command whose training would take more than :data:`MAX_FRAMES` frames.

    Args:
        frames: The frames at most (every episode at its cap where the command stops by
            episodes).
        what: How they were counted, e.g. ``"--runs 2 x 2 agents x --workers 16 x --episodes 50
            x --max-episode-steps 1000"``.
        hint: What to lower.
    """
    if frames > MAX_FRAMES:
        raise ConfigError(f"{what} is up to {frames:,} training frames; the limit is "
                          f"{MAX_FRAMES:,} per command (oi.experiments.budget.MAX_FRAMES); {hint}")


def check_exploration_steps(steps: int, what: str, hint: str) -> None:
    """Refuse exploration episodes of more than :data:`MAX_EXPLORATION_STEPS` steps in all.

    Args:
        steps: The steps at most (every episode at its step cap).
        what: How they were counted, e.g. ``"--episodes 10 x a step cap of 1,000"``.
        hint: What to lower.
    """
    if steps > MAX_EXPLORATION_STEPS:
        raise ConfigError(f"{what} is up to {steps:,} steps; the limit is "
                          f"{MAX_EXPLORATION_STEPS:,} per command "
                          f"(oi.experiments.budget.MAX_EXPLORATION_STEPS); {hint}")
