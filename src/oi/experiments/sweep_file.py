"""Sweep files: a grid of settings, in YAML or TOML, for the tabular or the deep experiment.

A sweep file names the experiment, the fixed settings, the grid (every combination is one grid
point, one Tune trial) and how many seeds each point runs. For example
(``docs/sweeps/fig6_lr_entropy.yaml``)::

    experiment: exploration        # or fourrooms
    agent: ac                      # exploration: oi or ac; fourrooms: method: ac, oc, oi, noint
    seeds: 2                       # seeds per grid point (fourrooms: runs), run inside its trial
    seed: 0                        # master seed of the first; seed s runs with seed + s
    settings:                      # fixed for every point: agent and run fields
      map_name: small
      mode: async
      workers: 16
      episodes_per_worker: 20
    grid:                          # all combinations
      learning_rate: [2.5e-4, 5.0e-4, 1.0e-3]  # per A2C update; A3C: / workers each
      entropy_coef: [0.01, 0.05]

Fourrooms files take ``method``, ``episodes``, ``slip``, ``max_steps`` and ``preset`` (the
fields of ``oi sweep fourrooms``); their grid and settings are fields of the method's config.
Exploration files' fields are those of the agent's config
(:class:`oi.agents.deep.config.DeepActorCriticConfig` and the Option-Interruption one) and of
:class:`oi.agents.deep.config.RunConfig`. Values are typed by the field they set: ``1e-4``,
which YAML reads as text, is the number 1e-4 for a float field.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oi.errors import ConfigError
from oi.utils.numbers import MAX_SEED, check_integer, is_real
from oi.utils.settings import typed_setting

#: Experiments a sweep file may name.
EXPERIMENTS = ("fourrooms", "exploration")
#: Keys every sweep file may have.
COMMON_KEYS = ("experiment", "name", "seeds", "seed", "settings", "grid", "cpus_per_trial",
               "max_concurrent_trials", "max_failures")
#: Keys of each experiment besides the common ones.
EXPERIMENT_KEYS = {
    "fourrooms": ("method", "episodes", "slip", "max_steps", "preset"),
    "exploration": ("agent",),
}
#: Most grid points one sweep may have.
MAX_POINTS = 10_000
#: Largest sweep file read.
MAX_SWEEP_FILE_BYTES = 1024**2
#: Most CPUs one trial may ask Ray for.
MAX_CPUS_PER_TRIAL = 1024


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes:
        experiment: ``"fourrooms"`` (tabular, Table I's task) or ``"exploration"`` (deep, Fig. 6).
        learner: The method (fourrooms: ac, oc, oi, noint) or agent (exploration: oi, ac).
        grid: Field -> values; every combination is a grid point, in file order.
        settings: Fields fixed for every point.
        seeds: Seeds (runs) per grid point.
        seed: Master seed.
        episodes: Episodes per run (fourrooms).
        slip: Slip model (fourrooms).
        max_steps: Episode cap (fourrooms).
        preset: Hyperparameter preset the fields override (fourrooms).
        name: A name for the sweep (its Tune experiment is ``NAME-HASH``).
        cpus_per_trial: CPUs Tune reserves for each trial (on one node).
        max_concurrent_trials: Trials Tune runs at once at most (0: as many as fit).
        max_failures: Tune's reruns of a trial that failed (its worker or node lost, or raised).
    """

    experiment: str
    learner: str
    grid: dict[str, list[Any]]
    settings: dict[str, Any] = field(default_factory=dict)
    seeds: int = 1
    seed: int = 0
    episodes: int = 1000
    slip: str = "paper"
    max_steps: int = 1000
    preset: str = "fourrooms"
    name: str = "sweep"
    cpus_per_trial: float = 1.0
    max_concurrent_trials: int = 0
    max_failures: int = 2

    def points(self) -> list[dict[str, Any]]:
        """Every grid point: the grid's combinations in file order (the last field fastest)."""
        combos = itertools.product(*self.grid.values())
        return [dict(zip(self.grid, values, strict=True)) for values in combos]

    def to_dict(self) -> dict[str, Any]:
        """Plain-type form (stored with the results)."""
        return dataclasses.asdict(self)

    def fingerprint(self) -> str:
        """A short hash of everything that decides the results (not the resources): a sweep
        resumes only into an experiment of the same fingerprint."""
        resources = ("cpus_per_trial", "max_concurrent_trials", "max_failures")
        decisive = {k: v for k, v in self.to_dict().items() if k not in resources}
        text = json.dumps(decisive, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:10]

    @property
    def tune_name(self) -> str:
        """The Tune experiment's folder name."""
        return f"{self.name}-{self.fingerprint()}"


def read_sweep_file(path: str | Path, *, trust_code: bool = False) -> SweepSpec:
    """Read and validate a ``.yaml``/``.yml`` or ``.toml`` sweep file.

    Args:
        path: The file.
        trust_code: Allow it to name modules to import (``options`` or ``env_id`` values of
            the forms ``package.module:function`` and ``module:Name-v0``;
            :mod:`oi.runners.trust`); built-in names need no permission.

    Raises:
        ConfigError: naming the file and the key: unreadable, not a mapping, an unknown key, an
            empty grid, a value of the wrong type, a field the learner's config lacks.
        UntrustedCodeError: it names a module to import and ``trust_code`` is false (nothing
            was imported).
    """
    target = Path(path)
    if not target.exists():
        raise ConfigError(f"sweep file {str(path)!r} does not exist")
    if not target.is_file():
        raise ConfigError(f"sweep file {str(path)!r} is not a regular file (a folder, a pipe or a "
                          "device); expected a .yaml, .yml or .toml file")
    suffix = target.suffix.lower()
    if suffix not in (".yaml", ".yml", ".toml"):
        raise ConfigError(f"sweep file {str(path)!r}: expected a .yaml, .yml or .toml file")
    try:
        size = target.stat().st_size
        if size > MAX_SWEEP_FILE_BYTES:
            raise ConfigError(f"sweep file {str(path)!r} has {size:,} bytes; a sweep file has at "
                              f"most {MAX_SWEEP_FILE_BYTES:,}")
        text = target.read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"sweep file {str(path)!r} is not UTF-8 text (byte {err.start}); "
                          "expected a .yaml, .yml or .toml file") from None
    except OSError as err:
        raise ConfigError(f"sweep file {str(path)!r} cannot be read: {err.strerror or err}") from None
    if "\x00" in text:
        raise ConfigError(f"sweep file {str(path)!r} holds NUL bytes; expected YAML or TOML text")
    try:
        if suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        elif suffix == ".toml":
            try:
                import tomllib
            except ImportError:  # pragma: no cover - Python 3.10
                import tomli as tomllib  # type: ignore[no-redef]
            data = tomllib.loads(text)
        else:
            raise ConfigError(f"sweep file {str(path)!r}: expected a .yaml, .yml or .toml file")
    except ConfigError:
        raise
    except Exception as err:  # the parsers' own error classes
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"sweep file {str(path)!r} cannot be parsed: {first}") from None
    where = f"sweep file {str(path)!r}"
    spec = sweep_from_dict(data, where=where)
    if spec.experiment == "exploration":
        from oi.runners.trust import check_trusted

        def named(key: str) -> list[str]:
            values = [spec.settings[key]] if key in spec.settings else []
            return [v for v in [*values, *spec.grid.get(key, [])] if isinstance(v, str)]

        check_trusted(where, options=named("options"), env_ids=named("env_id"), trust_code=trust_code)
    return spec


def sweep_from_dict(data: Any, *, where: str = "sweep") -> SweepSpec:
    """Validate the content of a sweep file (see the module's docstring).

    Raises:
        ConfigError: naming ``where`` and the offending key or value.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping of keys (experiment, grid, ...), got "
                          f"{type(data).__name__}")
    experiment = data.get("experiment")
    if experiment not in EXPERIMENTS:
        raise ConfigError(f"{where}: experiment must be one of {EXPERIMENTS}, got {experiment!r}")
    allowed = (*COMMON_KEYS, *EXPERIMENT_KEYS[experiment])
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown} for experiment {experiment!r}; expected "
                          f"some of {sorted(allowed)}")
    grid_data = data.get("grid")
    if not isinstance(grid_data, dict) or not grid_data:
        raise ConfigError(f"{where}: grid must map at least one field to a list of values")
    settings_data = data.get("settings", {})
    if not isinstance(settings_data, dict):
        raise ConfigError(f"{where}: settings must map fields to values, got {settings_data!r}")
    both = sorted(set(grid_data) & set(settings_data))
    if both:
        raise ConfigError(f"{where}: field(s) {both} are both in settings and in the grid")
    for key, values in grid_data.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}: grid.{key} must be a non-empty list of values, got "
                              f"{str(values)[:80]}")
    n_points = math.prod(len(v) for v in grid_data.values())
    if n_points > MAX_POINTS:
        raise ConfigError(f"{where}: the grid has {n_points:,} points; at most {MAX_POINTS:,}")
    common: dict[str, Any] = {
        "seeds": _count(where, "seeds", data.get("seeds", 1), 1),
        "seed": _count(where, "seed", data.get("seed", 0), 0),
        "name": _name(where, data.get("name", experiment)),
        "cpus_per_trial": _cpus(where, data.get("cpus_per_trial", 1.0)),
        "max_failures": _count(where, "max_failures", data.get("max_failures", 2), 0),
        "max_concurrent_trials": _count(where, "max_concurrent_trials",
                                        data.get("max_concurrent_trials", 0), 0),
    }
    if experiment == "fourrooms":
        spec = _fourrooms(where, data, grid_data, settings_data, common)
    else:
        spec = _exploration(where, data, grid_data, settings_data, common)
    return spec


def _count(where: str, key: str, value: Any, least: int, most: int = MAX_SEED) -> int:
    try:
        return check_integer(key, value, least, most)
    except ConfigError as err:
        raise ConfigError(f"{where}: {err}") from None


def _cpus(where: str, value: Any) -> float:
    if not is_real(value) or not 0 < value < MAX_CPUS_PER_TRIAL:
        raise ConfigError(f"{where}: cpus_per_trial must be a positive number below "
                          f"{MAX_CPUS_PER_TRIAL}, got {value!r}")
    return float(value)


def _name(where: str, value: Any) -> str:
    if not isinstance(value, str) or not value or not all(c.isalnum() or c in "-_." for c in value):
        raise ConfigError(f"{where}: name must be letters, digits, '-', '_' or '.', got {value!r}")
    return value


def _typed(where: str, key: str, value: Any, kind: Any) -> Any:
    """``value`` as a ``kind``, read as ``--set`` reads it (:func:`oi.utils.settings.typed_setting`)."""
    return typed_setting(f"{where}: {key}", value, kind)


def _field_types(*classes: type) -> dict[str, Any]:
    from typing import get_type_hints

    kinds: dict[str, Any] = {}
    for cls in classes:
        hints = get_type_hints(cls)
        for f in dataclasses.fields(cls):
            kinds.setdefault(f.name, hints[f.name])
    return kinds


def _typed_fields(where: str, section: str, values: dict[str, Any], kinds: dict[str, Any],
                  owner: str, *, grid: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key not in kinds:
            raise ConfigError(f"{where}: {section}.{key} is not a setting of {owner}; expected some of "
                              f"{sorted(kinds)}")
        if grid:
            out[key] = [_typed(where, f"{section}.{key}", v, kinds[key]) for v in value]
        else:
            out[key] = _typed(where, f"{section}.{key}", value, kinds[key])
    return out


def _fourrooms(where: str, data: dict[str, Any], grid: dict[str, Any], settings: dict[str, Any],
               common: dict[str, Any]) -> SweepSpec:
    from oi.agents.config import METHODS, PRESETS, preset

    method = data.get("method", "oi")
    if method not in METHODS:
        raise ConfigError(f"{where}: method must be one of {sorted(METHODS)}, got {method!r}")
    preset_name = data.get("preset", "fourrooms")
    if preset_name not in PRESETS:
        raise ConfigError(f"{where}: preset must be one of {sorted(PRESETS)}, got {preset_name!r}")
    if "interruption" in (*grid, *settings) and method in ("oi", "noint"):
        raise ConfigError(f"{where}: interruption is fixed by the method; sweep oi (with "
                          "interruption) and noint (without) separately")
    kinds = _field_types(METHODS[method])
    typed_grid = _typed_fields(where, "grid", grid, kinds, f"method {method!r}", grid=True)
    typed_settings = _typed_fields(where, "settings", settings, kinds, f"method {method!r}", grid=False)
    for key, values in typed_grid.items():  # a bad value is refused now, not after the others
        for value in values:
            _config_or_error(where, lambda key=key, value=value: preset(
                method, preset_name, **typed_settings, **{key: value}))
    slip = data.get("slip", "paper")
    if not isinstance(slip, str):
        raise ConfigError(f"{where}: slip must be a slip model's name, got {slip!r}")
    return SweepSpec(
        experiment="fourrooms", learner=method, grid=typed_grid, settings=typed_settings,
        episodes=_count(where, "episodes", data.get("episodes", 1000), 1), slip=slip,
        max_steps=_count(where, "max_steps", data.get("max_steps", 1000), 1), preset=preset_name,
        **common,
    )


def _exploration(where: str, data: dict[str, Any], grid: dict[str, Any], settings: dict[str, Any],
                 common: dict[str, Any]) -> SweepSpec:
    from oi.agents.deep.config import AGENTS, RunConfig, agent_config

    agent = data.get("agent", "oi")
    if agent not in AGENTS:
        raise ConfigError(f"{where}: agent must be one of {AGENTS}, got {agent!r}")
    agent_cls = type(agent_config(agent))
    kinds = _field_types(agent_cls, RunConfig)
    for reserved in ("seed",):
        kinds.pop(reserved, None)  # set per seed by the sweep
    typed_grid = _typed_fields(where, "grid", grid, kinds, f"agent {agent!r} or RunConfig", grid=True)
    typed_settings = _typed_fields(where, "settings", settings, kinds, f"agent {agent!r} or RunConfig",
                                   grid=False)
    spec = SweepSpec(experiment="exploration", learner=agent, grid=typed_grid, settings=typed_settings,
                     **common)
    for point in spec.points()[:1] + spec.points()[-1:]:
        _config_or_error(where, lambda point=point: deep_configs(spec, point, 0))
    for key, values in typed_grid.items():
        for value in values:
            _config_or_error(where, lambda key=key, value=value: deep_configs(
                spec, {**spec.points()[0], key: value}, 0))
    return spec


def _config_or_error(where: str, build: Any) -> None:
    try:
        build()
    except ConfigError as err:
        raise ConfigError(f"{where}: {err}") from None


def deep_configs(spec: SweepSpec, point: dict[str, Any], seed_index: int) -> tuple[Any, Any]:
    """The agent and run configs of one exploration grid point and seed.

    Settings and point fields go to whichever config has them (the agent's first); the run's
    seed is ``spec.seed + seed_index``. A run stops by ``episodes_per_worker`` when the sweep
    gives it and no ``total_frames``.
    """
    from oi.agents.deep.config import RunConfig, agent_config

    values = {**spec.settings, **point}
    agent_fields = {f.name for f in dataclasses.fields(type(agent_config(spec.learner)))}
    agent_values = {k: v for k, v in values.items() if k in agent_fields}
    run_values = {k: v for k, v in values.items() if k not in agent_fields}
    if run_values.get("episodes_per_worker") and "total_frames" not in run_values:
        run_values["total_frames"] = 0
    run_values.setdefault("checkpoint_seconds", 1e9)
    run_values["seed"] = spec.seed + seed_index
    return agent_config(spec.learner, **agent_values), RunConfig(**run_values)
