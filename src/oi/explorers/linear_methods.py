"""A linear chooser over the methods' targets (:mod:`oi.explorers.methods`), for direct policy search.

At each decision of :class:`oi.explorers.methods.MethodsExplorer` every method with a target is
scored by ``(phi / scale) . weights`` (:func:`phi`) and the argmax is taken (ties: the first
method, so the reference where it ties). With every weight 0 except a positive one on the
``is_reference`` column (:func:`reference_weights`) the chooser is the reference,
``frontier-gain-nodes``, exactly.

The weights are searched on the episodes' path length directly (augmented random search,
``docs/results/scripts/methods_ars.py``), not fitted to per-decision labels. They are kept as
``.npz`` (``weights``, ``scale``) or ``.json`` (``{"weights": [...], "scale": [...]}``), written
atomically (:func:`save_weights`) and checked on loading (:func:`load_weights`).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from oi.explorers.methods import METHOD_FEATURES, METHODS, Chooser, MethodMoment, MethodsExplorer
from oi.planning.view import RobotView

_K = len(METHODS)
_F = len(METHOD_FEATURES)
_TOTAL_GAIN = METHOD_FEATURES.index("total_gain_m2")
_IS_REFERENCE = METHOD_FEATURES.index("is_reference")
#: Decisions after which the ``late`` progress term is 1.
DECISIONS_SCALE: float = 50.0
#: The names of :func:`phi`'s columns, in order.
PHI_NAMES: tuple[str, ...] = (
    "is_reference",
    *(f"x:{n}" for n in METHOD_FEATURES),
    *(f"dx:{n}" for n in METHOD_FEATURES),
    *(f"method:{m}" for m in METHODS),
    *(f"early*dx:{n}" for n in METHOD_FEATURES),
    *(f"early*method:{m}" for m in METHODS),
    *(f"late*method:{m}" for m in METHODS),
)
#: Width of :func:`phi`'s rows.
PHI_SIZE: int = len(PHI_NAMES)


def progress(known_free_m2: float, total_gain_m2: float, decisions: int) -> tuple[float, float]:
    """``(early, late)``: how early the episode is, from what the robot knows (no true map).

    ``early = 1 - known / (known + total_gain)``: the share of the free area known plus the
    frontier's summed optimistic gain (an estimate of the house) that is not yet known; ``late =
    min(decisions / DECISIONS_SCALE, 1)``.
    """
    denominator = known_free_m2 + total_gain_m2
    early = 1.0 - known_free_m2 / denominator if denominator > 0 else 0.0
    return float(early), float(min(decisions / DECISIONS_SCALE, 1.0))


def phi(features: np.ndarray, known_free_m2: float, decisions: int) -> np.ndarray:
    """The feature map of the linear chooser: ``float64[len(METHODS), PHI_SIZE]``.

    Args:
        features: ``MethodMoment.features`` (``[len(METHODS), len(METHOD_FEATURES)]``).
        known_free_m2: Known free area now (m^2).
        decisions: Targets chosen so far this episode.

    Per method row, in the order of :data:`PHI_NAMES`: whether its target is the reference's (0/1);
    ``x = sign(f) log1p(|f|)`` of its 14 features; ``x`` minus the reference's row; the one-hot of
    the method; those differences and that one-hot times ``early``; the one-hot times ``late``
    (:func:`progress`: the estimated unknown share of the house, and the decisions so far over
    :data:`DECISIONS_SCALE`, at most 1).

    Raises:
        ValueError: ``features`` has the wrong shape.
    """
    features = np.asarray(features, dtype=np.float64)
    if features.shape != (_K, _F):
        raise ValueError(f"features must have shape {(_K, _F)}, got {features.shape}")
    early, late = progress(known_free_m2, float(features[0, _TOTAL_GAIN]), decisions)
    x = np.sign(features) * np.log1p(np.abs(features))
    dx = x - x[:1]
    eye = np.eye(_K)
    return np.concatenate([features[:, _IS_REFERENCE:_IS_REFERENCE + 1], x, dx, eye, early * dx, early * eye,
                           late * eye], axis=1)


def view_phi(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> np.ndarray:
    """:func:`phi` at a decision of ``explorer`` (the known free area read from ``view``)."""
    known_free = float(np.count_nonzero(view.known == view.free_value)) * view.pixel_area_m2
    return phi(moment.features, known_free, explorer.decisions)


def reference_weights(bonus: float = 1.0) -> np.ndarray:
    """``float64[PHI_SIZE]``: weights whose chooser is the reference (``bonus`` on ``is_reference``)."""
    w = np.zeros(PHI_SIZE)
    w[0] = bonus
    return w


def check_weights(weights: np.ndarray, scale: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(weights, scale)`` as float64 arrays of :data:`PHI_SIZE` (scale default: ones).

    Raises:
        ValueError: a wrong shape, a value that is not finite, or a scale that is not positive.
    """
    w = np.asarray(weights, dtype=np.float64)
    s = np.ones(PHI_SIZE) if scale is None else np.asarray(scale, dtype=np.float64)
    for name, a in (("weights", w), ("scale", s)):
        if a.shape != (PHI_SIZE,):
            raise ValueError(f"{name} must have shape ({PHI_SIZE},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite, got {a[~np.isfinite(a)][:3].tolist()} among them")
    if np.any(s <= 0):
        raise ValueError(f"scale must be positive, got {s[s <= 0][:3].tolist()} among them")
    return w, s


def linear_chooser(weights: np.ndarray, scale: np.ndarray | None = None) -> Chooser:
    """A :data:`oi.explorers.methods.Chooser`: the method with the largest ``(phi / scale) .
    weights`` among those with a target (ties: the first).

    Raises:
        ValueError: see :func:`check_weights`.
    """
    w, s = check_weights(weights, scale)
    effective = w / s

    def choose(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> int:
        score = view_phi(explorer, view, moment) @ effective
        score[[t is None for t in moment.targets]] = -np.inf
        return int(np.argmax(score))

    return choose


def save_weights(path: str | Path, weights: np.ndarray, scale: np.ndarray | None = None) -> None:
    """Write ``weights`` and ``scale`` to ``path`` (``.npz`` or ``.json``), atomically.

    Raises:
        ValueError: see :func:`check_weights`, or another suffix.
    """
    w, s = check_weights(weights, scale)
    path = Path(path)
    if path.suffix not in (".npz", ".json"):
        raise ValueError(f"weights file must end in .npz or .json, got {str(path)!r}")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            if path.suffix == ".npz":
                np.savez(fh, weights=w, scale=s, names=np.array(PHI_NAMES))
            else:
                fh.write(json.dumps({"weights": w.tolist(), "scale": s.tolist(),
                                     "names": list(PHI_NAMES)}).encode())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as an ordinary file (mkstemp's is private)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_weights(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(weights, scale)`` from a file written by :func:`save_weights`.

    Raises:
        ValueError: an unreadable file, a missing entry, or wrong weights (:func:`check_weights`),
            the message naming the file.
    """
    path = Path(path)
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                raw = {k: data[k] for k in ("weights", "scale") if k in data.files}
        elif path.suffix == ".json":
            raw = {k: np.asarray(v, dtype=np.float64) for k, v in json.loads(path.read_text()).items()
                   if k in ("weights", "scale")}
        else:
            raise ValueError(f"weights file must end in .npz or .json, got {str(path)!r}")
    except (OSError, ValueError, TypeError, json.JSONDecodeError) as error:
        raise ValueError(f"cannot read weights file {str(path)!r}: {error}") from error
    if "weights" not in raw:
        raise ValueError(f"weights file {str(path)!r} has no 'weights' entry")
    try:
        return check_weights(raw["weights"], raw.get("scale"))
    except ValueError as error:
        raise ValueError(f"weights file {str(path)!r}: {error}") from error
