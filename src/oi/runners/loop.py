"""The run loop every deep runner shares: resume, logging, progress, the checkpoint clock and
the shutdown.

A runner (sync A2C, A3C's processes, Ray's actors) builds its network and optimiser, then
hands :class:`RunLoop` one ``step`` at a time: the frames it collected, the episodes that
finished, the updates it applied and their scalars. The loop owns everything else, the same way
for every runner: the counters a resumed run continues from, ``scalars.csv`` / ``episodes.csv`` /
TensorBoard (one order of scalars), the progress bar and stop rule, checkpoints every
``checkpoint_every`` updates and ``checkpoint_seconds``, the final checkpoint, a stopped run's
one line, and closing the logs whatever happens.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from oi.agents.deep.config import DeepActorCriticConfig, RunConfig
from oi.agents.deep.learner import LOSS_NAMES
from oi.runners.checkpoint import save_checkpoint
from oi.runners.metrics import RunLogger
from oi.runners.progress import Progress, RestartLog, RunStoppedError
from oi.runners.run_folder import CheckpointClock, RunFolder, config_document

#: The order of an update's scalars in ``scalars.csv`` (others follow in the order given).
SCALAR_ORDER = (*LOSS_NAMES, "charts/fps", "losses/grad_norm", "charts/interruptions")


def ordered_scalars(parts: dict[str, float], fps: float) -> dict[str, float]:
    """An update's scalars with ``charts/fps``, in :data:`SCALAR_ORDER`."""
    values = {**parts, "charts/fps": fps}
    first = {name: values[name] for name in SCALAR_ORDER if name in values}
    return {**first, **{k: v for k, v in values.items() if k not in first}}


class RunLoop:
    """Counters, logs, progress and checkpoints of one training run.

    Args:
        agent: The agent's config.
        run: The run's config.
        folder: The run folder.
        resume: A loaded checkpoint to continue from (its counters), or None.
        show_progress: Draw the progress bar.
        tensorboard: Write TensorBoard event files.

    Attributes:
        start_frames: Frames done before this session (0, or the checkpoint's).
        start_episodes: Episodes each worker had finished before this session.
        updates: Updates applied so far (the checkpoint's included).
    """

    def __init__(self, agent: DeepActorCriticConfig, run: RunConfig, folder: RunFolder,
                 resume: dict[str, Any] | None, *, show_progress: bool = True,
                 tensorboard: bool = True) -> None:
        self.agent, self.run, self.folder = agent, run, folder
        self.resumed = resume is not None
        counters: dict[str, Any] = resume["counters"] if resume is not None else {
            "frames": 0, "updates": 0, "episodes": [0] * run.workers}
        self.start_frames = int(counters["frames"])
        self.updates = int(counters["updates"])
        self.start_episodes = list(counters["episodes"])
        self.show_progress, self.tensorboard = show_progress, tensorboard
        self.document = config_document(agent, run)
        self._state: Callable[[], dict[str, Any]] | None = None
        self._logger: RunLogger | None = None
        self._progress: Progress | None = None
        self._restarts: RestartLog | None = None
        self._clock: CheckpointClock | None = None

    def open(self, state: Callable[[], dict[str, Any]]) -> None:
        """Open the logs, the progress bar and the checkpoint clock (after any process that must
        not inherit their threads was forked).

        Args:
            state: What a checkpoint saves beside the config and counters: ``model``,
                ``optimizer`` (state dicts) and, where the runner has one, ``generator``.
        """
        self._state = state
        self._logger = RunLogger(self.folder.path, resume_frames=self.start_frames if self.resumed else None,
                                 tensorboard=self.tensorboard)
        self._progress = Progress(self.run, self.start_frames, self.start_episodes, show=self.show_progress)
        self._restarts = RestartLog(self.folder, self._progress)
        self._clock = CheckpointClock(self.run, self.updates)

    @property
    def logger(self) -> RunLogger:
        """The run's logs (after :meth:`open`)."""
        assert self._logger is not None, "open() first"
        return self._logger

    @property
    def progress(self) -> Progress:
        """The progress bar and stop rule (after :meth:`open`)."""
        assert self._progress is not None, "open() first"
        return self._progress

    @property
    def restarts(self) -> RestartLog:
        """The log of restarted workers (after :meth:`open`)."""
        assert self._restarts is not None, "open() first"
        return self._restarts

    @property
    def frames(self) -> int:
        """Frames done so far."""
        return self.progress.frames

    def collected(self, frames: int, finished: Iterable[Any] = ()) -> None:
        """``frames`` more frames were collected, in which the episodes ``finished`` ended."""
        self.progress.add_frames(frames)
        for episode in finished:
            self.episode(self.progress.frames, episode)

    def episode(self, frames: int, record: Any) -> None:
        """Log one finished episode at ``frames``."""
        self.logger.episode(frames, record)
        self.progress.add_episode(record)

    def advance(self, frames: int, updates: int) -> None:
        """Set the totals counted elsewhere (A3C's shared counters)."""
        self.progress.add_frames(frames - self.progress.frames)
        self.updates = updates

    def scalars(self, parts: dict[str, float], *, frames: int | None = None,
                update: int | None = None) -> None:
        """Log an update's scalars (with ``charts/fps`` at ``frames``) and redraw the bar."""
        at = self.progress.frames if frames is None else frames
        fps = self.progress.fps if frames is None else self.progress.fps_at(frames)
        self.logger.scalars(at, self.updates if update is None else update, ordered_scalars(parts, fps))
        self.progress.refresh()

    def updated(self, parts: dict[str, float] | Callable[[], dict[str, float]]) -> None:
        """One update was applied: log its scalars every ``log_every`` updates (``parts``, or
        a function that makes them), and checkpoint when due."""
        self.updates += 1
        if self.updates % self.run.log_every == 0:
            self.scalars(parts() if callable(parts) else parts)
        self.tick()

    def tick(self) -> None:
        """Checkpoint if the clock says so."""
        assert self._clock is not None, "open() first"
        if self._clock.due(self.updates):
            self.checkpoint()
            self._clock.reset(self.updates)

    def checkpoint(self) -> None:
        """Write the checkpoint (atomically) with the counters as they are now."""
        assert self._state is not None, "open() first"
        save_checkpoint(self.folder.checkpoint, agent=self.agent.agent, config=self.document,
                        counters={"frames": self.progress.frames, "updates": self.updates,
                                  "episodes": list(self.progress.episodes)},
                        **self._state())

    def stopped(self, reason: str, hint: str = "") -> RunStoppedError:
        """Checkpoint and the error that stops the run, saying how to continue it."""
        self.checkpoint()
        return RunStoppedError(
            f"{reason}; stopped at frame {self.progress.frames} with a checkpoint: continue with "
            f"`oi train exploration --resume {self.folder.path}{hint}`")

    def run_until_done(self, step: Callable[[], None], *, finish: Callable[[], None] | None = None,
                       cleanup: Callable[[], None] | None = None) -> dict[str, Any]:
        """Call ``step`` until the stop rule holds, then ``finish``, then the final checkpoint;
        whatever happens, ``cleanup`` and close the logs. Returns :meth:`result`."""
        try:
            while not self.progress.done():
                step()
            if finish is not None:
                finish()
            self.checkpoint()
        finally:
            try:
                if cleanup is not None:
                    cleanup()
            finally:
                self.close()
        return self.result()

    def close(self) -> None:
        """Close the progress bar and the logs."""
        if self._progress is not None:
            self._progress.close()
        if self._logger is not None:
            self._logger.close()

    def result(self, **extra: Any) -> dict[str, Any]:
        """The final counters: ``frames``, ``updates``, ``episodes`` (per worker), ``fps``."""
        return {"frames": self.progress.frames, "updates": self.updates,
                "episodes": self.progress.episodes, "fps": self.progress.fps, **extra}
