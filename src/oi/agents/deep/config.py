"""Configs of the deep agents and of a training run.

The deep Option-Interruption agent shares its interruption vocabulary with the tabular one
(:class:`oi.agents.config.InterruptionSettings`: discount, interruption, termination credit, the
interruption schedule, greedy deployment) and its validators; its own fields are the optimiser's.
Field defaults follow the paper where it says something (16 workers, γ = 0.99, the CNN of
Sec. IV-B) and A3C (Mnih et al. 2016) where it is silent; ``docs/deep.md`` lists each choice.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, TypeVar

from oi.agents.config import (
    GreedyTermination,
    InterruptionSettings,
    check_choice,
    check_count,
    check_positive,
    check_range,
    check_rate,
)
from oi.agents.registry import Method, methods
from oi.agents.validate import plain_fields
from oi.envs.registration import EXPLORATION_MAX_EPISODE_STEPS
from oi.errors import ConfigError
from oi.utils.numbers import MAX_SEED, is_real

#: The built-in deep agents (the command line's ``--agent``); every deep method of
#: :mod:`oi.agents.registry` is accepted by :func:`agent_config` and stored by name.
AGENTS = ("oi", "ac")
#: Runner modes: asynchronous A3C workers or synchronous batched A2C.
MODES = ("async", "sync")
#: How the deep agents scale the advantages of Eq. 6 and Eq. 7.
DeepAdvantageScale = Literal["none", "batch_rms"]
#: The option heads of the deep Option-Interruption agent.
OptionHeads = Literal["per_option", "scored"]

#: The exploration environment, the runs' default.
EXPLORATION_ID = "oi/Exploration-v0"
#: Any deep agent's config type (what :func:`effective_optimizer` returns is of the same type).
AgentConfig = TypeVar("AgentConfig", bound="DeepActorCriticConfig")

#: Most workers (A3C processes or A2C environments) a run may ask for on one machine.
MAX_WORKERS = 256
#: Most torch threads a run may ask for.
MAX_THREADS = 1024
#: Most environment frames one run may ask for: about 14 hours at the 2,000 frames/s of A2C on
#: 2 cores (the paper's setting is 1.6 million frames at most; the explorer experiment 900,000).
MAX_FRAMES = 10**8
#: Largest episode step cap of a run (the exploration environment's own cap is at most 10,000).
MAX_EPISODE_STEPS = 1_000_000
#: Most steps of one update's segment over all workers (``rollout_steps x workers``): the
#: learner re-evaluates them in one batched forward pass, whose activations grow with them.
MAX_SEGMENT_STEPS = 8192
#: Largest Adam step size: Adam moves every weight by about the step size per update, so beyond
#: 1 no network learns (smaller rates that still diverge are caught while training).
MAX_LEARNING_RATE = 1.0


@dataclass(frozen=True)
class DeepActorCriticConfig:
    """Hyperparameters of the primitive-action Actor-Critic (AC) baseline of Sec. IV-B.

    Attributes:
        gamma: Discount factor γ (the paper: 0.99 in Sec. IV-A; silent in IV-B, same used).
        learning_rate: Step size α of Adam, shared by every head (the paper gives none), for
            one update from a batch of ``workers`` segments (A2C's). It means the same in every
            mode: A3C's workers, each applying its own update, step with
            ``learning_rate / workers`` (:func:`effective_optimizer`, which every runner uses).
        adam_eps: ε of Adam.
        adam_beta1: Adam's decay β1 of the gradient's running mean (Kingma and Ba: 0.9), per
            A2C update; A3C's workers use ``adam_beta1 ** (1 / workers)``, which averages over
            as many frames (:func:`effective_optimizer`).
        adam_beta2: Adam's decay β2 of the squared gradient's running mean (0.999), per A2C
            update like ``adam_beta1``.
        value_coef: Weight of the critic loss ``(R_i − V(s_i))²`` against the policy loss.
        entropy_coef: Weight of the entropy bonus of the (meta-)policy (A3C's regulariser; the
            paper is silent, 0 turns it off).
        max_grad_norm: Global gradient-norm clip applied before each update (0 disables it).
        rollout_steps: ``t_max``: steps each worker collects before an update (A3C's n-step
            segment); returns are bootstrapped with ``V`` at the segment's last state.
        advantage_scale: ``"none"`` (the paper: ``R_i − V(s_i)``) or ``"batch_rms"``: the
            advantages of the policy (and termination) losses divided by their root mean square
            over the segment (:func:`oi.learn.torch_losses.scaled_advantages`); the critic
            still regresses the raw returns.
    """

    agent: ClassVar[str] = "ac"
    gamma: float = 0.99
    learning_rate: float = 2.5e-4
    adam_eps: float = 1e-5
    adam_beta1: float = 0.9
    adam_beta2: float = 0.999
    value_coef: float = 0.5
    entropy_coef: float = 0.05
    max_grad_norm: float = 0.5
    rollout_steps: int = 5
    advantage_scale: DeepAdvantageScale = "none"

    def __post_init__(self) -> None:
        plain_fields(self)
        check_range("gamma", self.gamma, 0.0, 1.0)
        check_positive("learning_rate", self.learning_rate)
        if self.learning_rate > MAX_LEARNING_RATE:
            raise ConfigError(f"learning_rate must be at most {MAX_LEARNING_RATE:g} (Adam moves each "
                              f"weight by about that much per update), got {self.learning_rate!r}")
        check_positive("adam_eps", self.adam_eps)
        for name in ("adam_beta1", "adam_beta2"):
            value = getattr(self, name)
            if not is_real(value) or not 0 <= value < 1:
                raise ConfigError(f"{name} must lie in [0, 1), got {value!r}")
        check_rate("value_coef", self.value_coef)
        check_rate("entropy_coef", self.entropy_coef)
        check_rate("max_grad_norm", self.max_grad_norm)
        check_count("rollout_steps", self.rollout_steps, 1, MAX_SEGMENT_STEPS)
        check_choice("advantage_scale", self.advantage_scale, DeepAdvantageScale)

    @property
    def uses_options(self) -> bool:
        """Whether the agent chooses options (else primitive actions)."""
        return False

    @property
    def uses_features(self) -> bool:
        """Whether the agent reads the options' features."""
        return False

    def to_dict(self) -> dict[str, Any]:
        """Plain-type fields, with the agent name, for config.json and checkpoints."""
        return {"agent": self.agent, **dataclasses.asdict(self)}


@dataclass(frozen=True)
class DeepOptionInterruptionConfig(DeepActorCriticConfig, InterruptionSettings):
    """Hyperparameters of the deep Option-Interruption agent (Algorithm 1 with A3C segments).

    The interruption settings (``interruption``, ``termination_credit``, ``interruption_after``,
    ``interruption_ramp``, ``greedy_termination``) are those of
    :class:`oi.agents.config.InterruptionSettings`; ``greedy_termination="value"`` needs option
    values, which the deep agent does not learn.

    The deep agent deploys with ``greedy_termination="loop_free"`` by default (the tabular agent:
    ``"sampled"``): measured on the exploration agent (the paper's move options, five trained
    runs, 10 starts each), the greedy rules that read ``β`` alone succeed in 0-1 of 10 episodes
    (the same egocentric picture recurs in different places, so deterministic choices cycle),
    loop-free in 7-10 of 10, the sampled policy in 9-10 of 10.

    Attributes:
        termination_coef: Weight of the termination loss of Eq. 7 (1 = the paper's rule with the
            same step size as the other heads; 0 freezes β_ω at its initial value).
        initial_termination: ``β_ω`` everywhere at the start (the paper's zero weights: 1/2).
        option_prior: Logits added to the meta-policy at the start, one per option (none: a
            uniform start, as in the paper). Where one option is an existing method worth
            following (the ``gain_rate`` planner option is the best classic explorer), a prior
            for it starts the agent at that method and lets learning improve on it.
        heads: ``"per_option"``: the paper's heads, one meta-policy logit and one termination per
            option index; ``"scored"``: the options describe themselves and one small network
            scores each from the observation's embedding and its features, with weights shared
            across options (:class:`oi.agents.deep.network.OptionScorer`; any number of options,
            in any order; no ``option_prior``).
        score_hidden: Hidden units of each scorer of the scored heads.
    """

    agent: ClassVar[str] = "oi"
    greedy_termination: GreedyTermination = "loop_free"
    termination_coef: float = 1.0
    initial_termination: float = 0.5
    option_prior: tuple[float, ...] = ()
    heads: OptionHeads = "per_option"
    score_hidden: int = 64

    def __post_init__(self) -> None:
        DeepActorCriticConfig.__post_init__(self)
        self.check_interruption_settings()
        check_rate("termination_coef", self.termination_coef)
        check_range("initial_termination", self.initial_termination, 1e-6, 1 - 1e-6)
        if not isinstance(self.option_prior, (tuple, list)) or not all(
                is_real(v) and abs(v) < 1e6 for v in self.option_prior):
            raise ConfigError(f"option_prior must be a list of finite logits, got {self.option_prior!r}")
        object.__setattr__(self, "option_prior", tuple(float(v) for v in self.option_prior))
        if self.greedy_termination == "value":
            raise ConfigError("greedy_termination='value' needs learned option values, which the "
                              "deep agent has not; choose threshold, sampled, preferred or never")
        check_choice("heads", self.heads, OptionHeads)
        check_count("score_hidden", self.score_hidden, 1)
        if self.heads == "scored" and self.option_prior:
            raise ConfigError("option_prior gives logits per option index, which scored heads do not "
                              "have; drop it (describe the preferred option in its features)")

    @property
    def uses_features(self) -> bool:
        """Whether the agent reads the options' features (scored heads)."""
        return self.heads == "scored"

    @property
    def uses_options(self) -> bool:
        """Option-Interruption chooses options."""
        return True


@dataclass(frozen=True)
class RunConfig:
    """A training run: environment, options, parallelism, length, logging and checkpoints.

    Attributes:
        env_id: A Gymnasium id (registered; ``oi/Exploration-v0`` by default). A user's own
            image-observation environment works once it is registered.
        env_kwargs: Keyword arguments of ``gymnasium.make`` for the environment.
        map_name: The exploration map (a built-in name or a map file); passed to the
            exploration environment as ``map_name`` unless ``env_kwargs`` names one.
        options: The options of Option-Interruption: a library name
            (:data:`oi.options.library.LIBRARIES`: ``moves``, ``moves-one-step``, ``planners``) or
            ``"package.module:function"``, a function ``env -> OptionSet``.
        max_episode_steps: Step cap of an episode (a ``TimeLimit``; 0: the registered cap).
        workers: Parallel workers (A3C) or environments stepped together (A2C); the paper: 16.
        mode: ``"async"`` (A3C: shared-memory worker processes, Hogwild updates, as in the
            paper) or ``"sync"`` (A2C: one batched forward pass over all environments).
        total_frames: Stop after this many environment steps in total (0: no frame limit).
        episodes_per_worker: Stop once every worker has finished this many episodes (0: none).
        seed: The master seed; every other seed is derived from it.
        device: ``"cpu"`` or ``"cuda"`` (sync mode and the learner; async workers use the CPU).
        checkpoint_every: Write a checkpoint every this many updates (counted globally).
        checkpoint_seconds: Also write one whenever this many seconds have passed since the last
            (so that a kill loses at most that much), and always at the end.
        log_every: Write update scalars (losses) every this many updates.
        threads: Torch threads of the learner in sync mode (0: calibrate between 1 and all
            cores); async workers always use one thread each.
        envs_per_worker: Async mode: environments each A3C worker process steps together (one
            batched acting pass per step) and learns from in one update of their segments, so
            ``workers / envs_per_worker`` processes apply updates (which sets the per-update
            rate, :func:`effective_optimizer`) and ``workers`` environments run in all, each
            counting its own episodes. 1 (the default): A3C as the paper runs it, one
            environment per worker. It must divide ``workers``; sync mode already steps every
            environment together (1 only).
        vectorised_options: Run options with their vectorised implementation where they have
            one (the move options); False forces the general per-environment path.
        init: Start the network from another run's weights: a run folder (its checkpoint) or a
            checkpoint file, e.g. an imitation run's (``oi train explorer-imitation``). Only the
            network's weights are taken (the optimiser, counters and draws start fresh), loaded
            weights-only; its agent, heads, options and observation must be this run's
            (:func:`oi.runners.run_folder.init_weights`). Empty: the paper's initialisation.
    """

    env_id: str = EXPLORATION_ID
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    map_name: str = "default"
    options: str = "moves"
    max_episode_steps: int = 1000
    workers: int = 16
    mode: str = "sync"
    total_frames: int = 200_000
    episodes_per_worker: int = 0
    seed: int = 0
    device: str = "cpu"
    checkpoint_every: int = 500
    checkpoint_seconds: float = 60.0
    log_every: int = 10
    threads: int = 0
    vectorised_options: bool = True
    init: str = ""
    envs_per_worker: int = 1

    def __post_init__(self) -> None:
        plain_fields(self)
        if self.mode not in MODES:
            raise ConfigError(f"mode must be one of {MODES}, got {self.mode!r}")
        if not isinstance(self.env_id, str) or not self.env_id:
            raise ConfigError(f"env_id must name a Gymnasium environment, got {self.env_id!r}")
        if not isinstance(self.map_name, str) or not self.map_name:
            raise ConfigError(f"map_name must name a map, got {self.map_name!r}")
        if not isinstance(self.env_kwargs, dict):
            raise ConfigError(f"env_kwargs must be a dict, got {self.env_kwargs!r}")
        if not isinstance(self.options, str) or not self.options:
            raise ConfigError(f"options must name an option library or module:function, got "
                              f"{self.options!r}")
        check_count("workers", self.workers, 1, MAX_WORKERS)
        for name in ("checkpoint_every", "log_every"):
            check_count(name, getattr(self, name), 1)
        check_count("max_episode_steps", self.max_episode_steps, 0, MAX_EPISODE_STEPS)
        check_count("total_frames", self.total_frames, 0, MAX_FRAMES)
        check_count("episodes_per_worker", self.episodes_per_worker, 0)
        check_count("seed", self.seed, 0, MAX_SEED)
        check_count("threads", self.threads, 0, MAX_THREADS)
        check_count("envs_per_worker", self.envs_per_worker, 1, MAX_WORKERS)
        if self.workers % self.envs_per_worker:
            raise ConfigError(f"envs_per_worker {self.envs_per_worker} must divide workers "
                              f"{self.workers} (each A3C process steps that many of the environments)")
        if self.envs_per_worker != 1 and self.mode != "async":
            raise ConfigError(f"envs_per_worker {self.envs_per_worker} applies to async mode; sync mode "
                              "steps all workers' environments together already (leave it at 1)")
        check_positive("checkpoint_seconds", self.checkpoint_seconds)
        if self.total_frames == 0 and self.episodes_per_worker == 0:
            raise ConfigError("a run needs total_frames or episodes_per_worker > 0, got both 0")
        if self.frames_at_most() > MAX_FRAMES:
            raise ConfigError(
                f"episodes_per_worker {self.episodes_per_worker:,} x workers {self.workers} x "
                f"up to {self._step_cap():,} steps per episode is up to {self.frames_at_most():,} "
                f"frames; the limit is {MAX_FRAMES:,} per run (oi.agents.deep.config.MAX_FRAMES): "
                "lower episodes_per_worker or set total_frames")
        if not isinstance(self.device, str) or (
                self.device not in ("cpu", "cuda") and not self.device.startswith("cuda:")):
            raise ConfigError(f"device must be 'cpu' or 'cuda', got {self.device!r}")
        if not isinstance(self.vectorised_options, bool):
            raise ConfigError(f"vectorised_options must be true or false, got "
                              f"{self.vectorised_options!r}")
        if not isinstance(self.init, str):
            raise ConfigError(f"init must be the path of a run folder or checkpoint (or empty), got "
                              f"{self.init!r}")

    @property
    def update_processes(self) -> int:
        """The A3C worker processes, each applying its own updates: ``workers /
        envs_per_worker``."""
        return self.workers // self.envs_per_worker

    def _step_cap(self) -> int:
        if self.max_episode_steps:
            return self.max_episode_steps
        return EXPLORATION_MAX_EPISODE_STEPS if self.env_id == EXPLORATION_ID else 1

    def frames_at_most(self) -> int:
        """The frames the run takes at most: ``total_frames``, else every worker's episodes at
        the step cap (at least one step each where the environment's cap is unknown)."""
        if self.total_frames:
            return self.total_frames
        return self.workers * self.episodes_per_worker * self._step_cap()

    def make_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``gymnasium.make``: ``env_kwargs``, the map for exploration, and
        the step cap."""
        kwargs = dict(self.env_kwargs)
        if self.env_id == EXPLORATION_ID and kwargs.get("maps") is None:
            kwargs.setdefault("map_name", self.map_name)
            if self.max_episode_steps:
                kwargs.setdefault("max_steps", self.max_episode_steps)
        if self.max_episode_steps:
            kwargs["max_episode_steps"] = self.max_episode_steps
        return kwargs

    def to_dict(self) -> dict[str, Any]:
        """Plain-type fields for config.json and checkpoints."""
        return dataclasses.asdict(self)


#: A deep agent's config.
DeepAgentConfig = DeepActorCriticConfig | DeepOptionInterruptionConfig

#: Optimiser fields whose meaning is per A2C update (:func:`effective_optimizer` converts them).
OPTIMIZER_FIELDS = ("learning_rate", "adam_beta1", "adam_beta2")


def per_worker_updates(config: AgentConfig, workers: int) -> AgentConfig:
    """The optimiser settings that make ``workers`` Hogwild workers, each applying its own
    update from its own segment (A3C), move the weights as fast per frame as one batched update
    of the ``workers`` segments does (A2C): ``learning_rate / workers``, and Adam's decays
    ``β ** (1 / workers)``, so that its running means average over as many frames.

    Adam's step is about ``learning_rate`` per weight and update whatever the gradient's size
    (its running means normalise it, and so does clipping), so A3C's ``workers`` times more
    updates per frame move the weights ``workers`` times faster per frame than A2C's at the
    same learning rate (``docs/deep.md`` has the measurements: at A2C's rate A3C's AC collapsed
    into walking into walls).

    Args:
        config: An agent's config, its optimiser settings per A2C update.
        workers: The A3C workers.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    return dataclasses.replace(
        config,
        learning_rate=config.learning_rate / workers,
        adam_beta1=config.adam_beta1 ** (1.0 / workers),
        adam_beta2=config.adam_beta2 ** (1.0 / workers),
    )


def effective_optimizer(config: AgentConfig, run: RunConfig) -> AgentConfig:
    """The agent's config with the optimiser settings ``run`` steps with: the one place where
    the user's settings (per A2C update, the same in every mode) become the runner's.

    Sync mode (A2C, here or with Ray's environment workers) applies one update per batch of
    ``run.workers`` segments: the settings as given. Async mode (A3C, worker processes here or
    Ray actors) applies one update per worker's segment: :func:`per_worker_updates`.
    """
    return per_worker_updates(config, run.update_processes) if run.mode == "async" else config


def optimizer_record(config: DeepActorCriticConfig, run: RunConfig) -> dict[str, Any]:
    """What config.json records of the optimiser a run steps with (beside the agent's own
    settings): the effective values of :data:`OPTIMIZER_FIELDS` and the rule that made them."""
    effective = effective_optimizer(config, run)
    n = run.update_processes
    rule = (f"A3C: each of the {n} workers applies its own update, so learning_rate / "
            f"{n} and Adam's decays ** (1/{n})" if run.mode == "async"
            else "A2C: one update per batch of the workers' segments, the settings as given")
    return {**{name: getattr(effective, name) for name in OPTIMIZER_FIELDS}, "rule": rule}


def check_segment(agent: DeepActorCriticConfig, run: RunConfig) -> None:
    """Refuse a segment of more than :data:`MAX_SEGMENT_STEPS` steps over all workers.

    Raises:
        ConfigError: naming ``rollout_steps``, ``workers`` and the limit.
    """
    steps = agent.rollout_steps * run.workers
    if steps > MAX_SEGMENT_STEPS:
        raise ConfigError(f"rollout_steps {agent.rollout_steps} x workers {run.workers} is "
                          f"{steps:,} steps per update; at most {MAX_SEGMENT_STEPS:,} "
                          "(oi.agents.deep.config.MAX_SEGMENT_STEPS): lower --rollout-steps or "
                          "--workers")


def deep_method(agent: str) -> Method:
    """The deep method (:mod:`oi.agents.registry`) called ``agent``.

    Raises:
        ConfigError: none of that name is registered (naming the registered ones).
    """
    known = methods("deep")
    if not isinstance(agent, str) or agent not in known:
        raise ConfigError(f"unknown agent {agent!r}; expected one of {tuple(known)}")
    method = known[agent]
    if method.build_network is None:
        raise ConfigError(f"deep method {agent!r} is registered without a build_network")
    return method


def agent_config(agent: str, **fields: Any) -> DeepActorCriticConfig:
    """The config of ``agent`` (``"oi"``, ``"ac"`` or another registered deep method) with
    ``fields`` overriding its defaults.

    Raises:
        ConfigError: ``agent`` is unknown, or a field does not belong to that agent.
    """
    method = deep_method(agent)
    cls = method.config_class
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise ConfigError(f"agent {agent!r} has no setting(s) {unknown}; expected some of {sorted(known)}")
    config = cls(**{**method.defaults, **fields})
    if not isinstance(config, DeepActorCriticConfig):
        raise ConfigError(f"deep method {agent!r}: its config class must derive from "
                          f"DeepActorCriticConfig, got {cls.__name__}")
    return config


#: Fields of configs written by oi 0.1 that have a new home (read when loading old run folders).
_RENAMED = {"option_mode": None, "termination_greedy_threshold": None}


def agent_config_from_dict(data: dict[str, Any]) -> DeepActorCriticConfig:
    """Inverse of :meth:`DeepActorCriticConfig.to_dict`."""
    fields_ = {k: v for k, v in data.items() if k not in _RENAMED}
    agent = fields_.pop("agent", None)
    if not isinstance(agent, str):
        raise ConfigError(f"an agent config needs an 'agent' name, got {agent!r}")
    return agent_config(agent, **fields_)


def run_config_from_dict(data: dict[str, Any]) -> RunConfig:
    """Inverse of :meth:`RunConfig.to_dict`."""
    known = {f.name for f in dataclasses.fields(RunConfig)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"run config has unknown field(s) {unknown}")
    return RunConfig(**data)
