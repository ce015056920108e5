"""Writing episodes to animated GIF or MP4 files, atomically."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from oi.errors import ConfigError
from oi.utils.numbers import check_integer

#: Suffixes :func:`write_animation` can write.
ANIMATION_SUFFIXES: tuple[str, ...] = (".gif", ".mp4")
#: Most frames per second (a GIF counts a frame's time in hundredths of a second).
MAX_FPS: int = 100


def check_animation(path: str | os.PathLike[str], fps: int, scale: int) -> None:
    """Refuse, before an episode is run for it, an animation :func:`write_animation` cannot
    write: another suffix than :data:`ANIMATION_SUFFIXES`, ``fps`` outside ``[1, MAX_FPS]`` or
    ``scale`` below 1.

    Raises:
        ConfigError: naming the value.
    """
    if Path(path).suffix.lower() not in ANIMATION_SUFFIXES:
        raise ConfigError(f"--out {path}: expected a file ending in {' or '.join(ANIMATION_SUFFIXES)}")
    check_integer("fps", fps, 1, MAX_FPS)
    check_integer("scale", scale, 1)


def write_animation(
    frames: Sequence[np.ndarray], path: str | os.PathLike[str], fps: int, scale: int = 1
) -> None:
    """Write RGB ``frames`` to ``path`` (``.gif`` via Pillow, ``.mp4`` via ffmpeg).

    Each frame is enlarged ``scale`` times as it is written (one enlarged frame at a time, so the
    frames can be kept small in memory). The file is written beside its target under a
    temporary name and renamed onto it, so an interrupted run never leaves half a video.

    Raises:
        ConfigError: an unsupported suffix, no frames, ``fps < 1`` or ``scale < 1``.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    check_animation(path, fps, scale)
    if not frames:
        raise ConfigError("no frames to write")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates the file private; give it the usual mode
    try:
        if suffix == ".gif":
            from PIL import Image

            images = (Image.fromarray(_enlarge(f, scale)) for f in frames)
            first = next(images)
            first.save(tmp, format="GIF", save_all=True, append_images=images,
                       duration=round(1000.0 / fps), loop=0)
        else:
            import imageio.v2 as imageio

            with imageio.get_writer(tmp, fps=fps, format="FFMPEG", macro_block_size=1) as writer:
                for frame in frames:
                    writer.append_data(_even(_enlarge(frame, scale)))  # type: ignore[attr-defined]
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _enlarge(frame: np.ndarray, scale: int) -> np.ndarray:
    """Each pixel as a ``scale x scale`` block."""
    return frame if scale == 1 else frame.repeat(scale, axis=0).repeat(scale, axis=1)


def _even(frame: np.ndarray) -> np.ndarray:
    """Pad to even sides (the H.264 encoder needs them) with white."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), constant_values=255)
