"""Learning from the teacher: behaviour cloning with dataset aggregation (DAgger), in a run folder.

Iteration 0 labels the teacher's own episodes on new generated training houses
(:func:`oi.runners.dagger.collect_episode`) and trains the Option-Interruption network to
imitate them (:func:`oi.agents.deep.imitation.imitation_loss`: the meta-policy to the teacher's
choices, the terminations to its interruptions). Iterations 1 .. n roll out the network of the
previous iteration on fresh training houses, as deployed, label the states *it* visits with the
teacher, add them to the data set and train again on everything (Ross, Gordon and Bagnell 2011).
Each iteration's network is trained from the previous one's weights.

The run folder is an ordinary run folder (``config.json``, ``checkpoint.pt``: ``oi eval``,
``oi explore --policy oi --run`` and ``oi train exploration --init`` take it), plus::

    imitation.json           the settings and, per iteration, data, labelling cost and fit
    data/iter-NN/episode-MMMM.npz   labelled episodes (oi.runners.imitation_data)
    weights/iter-NN.pt       the network after iteration NN (a checkpoint; --init takes it)

Started again on the same folder with the same settings, it goes on from its files (a killed run
loses at most the episode or the iteration's training it was in); with other settings it refuses.
Same settings, same files: every draw flows from the master seed, training runs on one thread.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from oi.agents.deep.config import DeepOptionInterruptionConfig, RunConfig, agent_config
from oi.agents.deep.imitation import (
    ImitationBatch,
    ImitationLoss,
    choice_regret,
    imitation_loss,
    switch_labels,
)
from oi.agents.deep.network import build_network
from oi.envs.exploration.observation import parse_observation
from oi.errors import CheckpointError, ConfigError
from oi.explorers.teacher import Teacher, TeacherLike
from oi.options.library import targets_library
from oi.planning.targets import RANKINGS
from oi.runners.checkpoint import load_checkpoint, save_checkpoint
from oi.runners.dagger import CollectSettings, collect_episode, episode_seed
from oi.runners.envs import network_spec
from oi.runners.imitation_data import read_dataset, read_shard, shard_path, write_shard
from oi.runners.run_folder import RunFolder, config_document
from oi.utils.atomic import write_json

#: The file of the imitation settings and figures in a run folder.
IMITATION_FILE = "imitation.json"

#: Rewards the learner may be trained with (environment settings, ``oi/Exploration-v0``):
#: ``eq8``, the paper's Eq. 8 (area seen, a time penalty, collisions, success); ``steps``, the
#: same without the area term: minus 0.05 per step until the coverage threshold, plus the
#: success reward, so that with a discount near 1 the return is the path to the threshold.
#: Eq. 8 with γ 0.99 rewards seeing area *soon* (a reward 100 steps ahead counts a third),
#: which is what gain / distance already does, not a short path to 95% coverage.
REWARDS: dict[str, dict[str, float]] = {
    "eq8": {},
    "steps": {"area_reward": 0.0},
}


@dataclass(frozen=True)
class ImitationConfig:
    """Settings of an imitation run (every field is recorded in ``imitation.json``).

    Attributes:
        k: Target options (``targets-K``) and the teacher's candidates.
        observation: What the network sees (the exploration environment's ``observation``).
        houses: Labelled episodes (each on a new generated training house) per DAgger iteration.
        teacher_houses: Labelled episodes of the teacher's own (iteration 0; 0: ``houses``).
        dagger_iterations: Iterations after the teacher's own (0: behaviour cloning only).
        mid_route_rate: Share of the states along routes that are labelled.
        slack: The teacher's simulation slack, steps (:class:`oi.explorers.teacher.Teacher`).
        teacher_share: DAgger's β in iterations 1..n: probability that the teacher's answer is
            followed at a labelled state of the learner's episode (0: the learner's own).
        greedy_rollouts: The learner acts as deployed greedily (else it samples) in iterations
            1..n.
        epochs: Passes over the aggregated data per iteration.
        batch_size: States per update.
        learning_rate: Adam's step size.
        weight_decay: Adam's L2 penalty on the weights (the data sets are small).
        loss: How the teacher's answers become targets.
        reward: The reward of the episodes (a key of :data:`REWARDS`): the critic's target and
            the fine-tuning's reward.
        gamma: Discount of the critic's target (the fine-tuning's γ).
        score_hidden: Hidden units of the scored heads.
        max_steps: Step cap of the labelled episodes (a lost learner's episode would otherwise
            run to the environment's cap, labelled at every decision); not the deployed cap.
        ranking: Whose candidates and order the target options and the teacher take, and the
            rule the teacher continues with (a key of :data:`oi.planning.targets.RANKINGS`):
            ``clusters`` (options ``targets-K``, the cluster rule ``frontier-gain``) or ``nodes``
            (options ``targets-nodes-K``, ``frontier-gain-nodes``, the strongest classic: a
            learner that only ever takes option 1 is then that explorer).
        maps: Where the episodes run: ``"generated"`` (a new training house each episode, the
            default), a folder of map files (one drawn each episode), or one map (a built-in
            name, ``house-SEED`` or a file; small tests).
        seed: The master seed.
    """

    k: int = 4
    observation: str = "paper+global+trail"
    houses: int = 16
    teacher_houses: int = 0
    dagger_iterations: int = 2
    mid_route_rate: float = 0.25
    slack: float = 10.0
    teacher_share: float = 0.0
    greedy_rollouts: bool = True
    epochs: int = 30
    batch_size: int = 64
    learning_rate: float = 1e-3
    weight_decay: float = 0.0
    loss: ImitationLoss = field(default_factory=ImitationLoss)
    reward: str = "eq8"
    gamma: float = 0.99
    score_hidden: int = 64
    max_steps: int = 600
    ranking: str = "clusters"
    maps: str = "generated"
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.loss, dict):
            object.__setattr__(self, "loss", ImitationLoss(**self.loss))
        for name, low in (("k", 1), ("houses", 1), ("teacher_houses", 0), ("dagger_iterations", 0),
                          ("epochs", 1), ("batch_size", 1), ("score_hidden", 1), ("max_steps", 1),
                          ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ConfigError(f"{name} must be an integer >= {low}, got {value!r}")
        if self.k > 64:
            raise ConfigError(f"k must be at most 64 (targets-K), got {self.k}")
        for name in ("mid_route_rate", "teacher_share", "gamma"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
                raise ConfigError(f"{name} must lie in [0, 1], got {value!r}")
        if not (isinstance(self.learning_rate, (int, float)) and self.learning_rate > 0
                and math.isfinite(self.learning_rate)):
            raise ConfigError(f"learning_rate must be a finite number > 0, got {self.learning_rate!r}")
        if not (isinstance(self.weight_decay, (int, float)) and self.weight_decay >= 0
                and math.isfinite(self.weight_decay)):
            raise ConfigError(f"weight_decay must be a finite number >= 0, got {self.weight_decay!r}")
        if self.reward not in REWARDS:
            raise ConfigError(f"reward must be one of {sorted(REWARDS)}, got {self.reward!r}")
        if self.ranking not in RANKINGS:
            raise ConfigError(f"ranking must be one of {sorted(RANKINGS)}, got {self.ranking!r}")
        self.teacher()  # checks the slack
        parse_observation(self.observation)

    def run_config(self, **fields: Any) -> RunConfig:
        """The run the learner is trained, fine-tuned and deployed in: a new generated house
        every episode, the ``targets-K`` options, this observation."""
        env_kwargs: dict[str, Any] = {"observation": self.observation, **REWARDS[self.reward]}
        if self.maps == "generated" or Path(self.maps).is_dir():
            env_kwargs["maps"] = self.maps
        else:
            env_kwargs["map_name"] = self.maps
        settings: dict[str, Any] = {
            "env_kwargs": env_kwargs, "options": targets_library(self.k, self.ranking),
            "max_episode_steps": 0, "mode": "sync", "seed": self.seed, "threads": 1}
        settings.update(fields)
        return RunConfig(**settings)

    def teacher(self) -> Teacher:
        """The teacher of this run: ``k`` candidates and the ranking's rule, ``slack``."""
        return Teacher(self.k, slack=self.slack, rule=RANKINGS[self.ranking])

    def agent_config(self) -> DeepOptionInterruptionConfig:
        """The agent: Option-Interruption with scored heads (its other settings the defaults,
        the fine-tuning's)."""
        agent = agent_config("oi", heads="scored", score_hidden=self.score_hidden, gamma=self.gamma)
        assert isinstance(agent, DeepOptionInterruptionConfig)
        return agent

    def to_dict(self) -> dict[str, Any]:
        """Plain types, for ``imitation.json``."""
        return dataclasses.asdict(self)


def batch_of(rows: dict[str, np.ndarray], index: np.ndarray, device: torch.device | str = "cpu",
             channels: tuple[int, ...] | None = None) -> ImitationBatch:
    """The labelled states ``index`` of ``rows`` as tensors (``channels``: keep only these
    observation channels)."""
    def tensor(array: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(array)).to(device)

    observation = rows["observation"][index]
    if channels is not None:
        observation = observation[:, list(channels)]
    return ImitationBatch(
        observation=tensor(observation),
        features=tensor(rows["features"][index].astype(np.float32)),
        available=tensor(rows["available"][index]),
        running=tensor(rows["running"][index].astype(np.int64)),
        costs=tensor(rows["costs"][index].astype(np.float32)),
        continue_cost=tensor(rows["continue_cost"][index].astype(np.float32)),
        value_target=tensor(rows["return_to_go"][index].astype(np.float32)),
    )


def fit(model: torch.nn.Module, rows: dict[str, np.ndarray], loss: ImitationLoss, *, epochs: int,
        batch_size: int, learning_rate: float, seed: int, channels: tuple[int, ...] | None = None,
        weight_decay: float = 0.0,
        on_epoch: Callable[[int, dict[str, float]], None] | None = None) -> dict[str, float]:
    """Train ``model`` to imitate the labelled states ``rows`` (Adam, shuffled minibatches
    drawn from ``seed``); returns the last epoch's mean losses."""
    optimizer = torch.optim.Adam(model.parameters(), lr=learning_rate, weight_decay=weight_decay)
    generator = torch.Generator().manual_seed(seed)
    n = len(rows["kind"])
    model.train()
    means: dict[str, float] = {}
    for epoch in range(epochs):
        order = torch.randperm(n, generator=generator).numpy()
        sums: dict[str, float] = {}
        for start in range(0, n, batch_size):
            index = order[start : start + batch_size]
            total, parts = imitation_loss(model, batch_of(rows, index, channels=channels), loss)
            optimizer.zero_grad(set_to_none=True)
            total.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            optimizer.step()
            for key, value in parts.items():
                sums[key] = sums.get(key, 0.0) + value * len(index)
        means = {key: value / n for key, value in sums.items()}
        if on_epoch is not None:
            on_epoch(epoch, means)
    model.eval()
    return means


def imitation_figures(model: torch.nn.Module, rows: dict[str, np.ndarray], loss: ImitationLoss, *,
                      channels: tuple[int, ...] | None = None, batch_size: int = 256) -> dict[str, float]:
    """How well ``model`` imitates the labelled states ``rows``, greedily, at its decisions
    (states where no option runs): the share where its most probable option is the teacher's
    choice, the mean steps its choice loses against the teacher's (regret; a lower bound where
    its choice's cost is one) beside the regret of always taking the first option (for
    ``targets-K``: the classic rule), the share of decisions where it departs from the first
    option; and the accuracy of its interruptions (``β > 0.5`` against the teacher's label) at
    states where an option runs."""
    agree: list[np.ndarray] = []
    regret: list[np.ndarray] = []
    first: list[np.ndarray] = []
    departs: list[np.ndarray] = []
    beta_right: list[np.ndarray] = []
    switch_share: list[np.ndarray] = []
    n = len(rows["kind"])
    with torch.no_grad():
        for start in range(0, n, batch_size):
            index = np.arange(start, min(n, start + batch_size))
            batch = batch_of(rows, index, channels=channels)
            out = model(batch.observation, batch.features)
            a, r, labelled = choice_regret(out.logits, batch.available, batch.costs)
            deciding = labelled & (batch.running < 0)
            agree.append(a[deciding].numpy())
            regret.append(r[deciding].numpy())
            _, r0, _ = choice_regret(torch.where(torch.arange(batch.costs.shape[1]) == 0, 1.0, 0.0).expand_as(
                out.logits), batch.available, batch.costs)
            first.append(r0[deciding].numpy())
            choice = torch.where(batch.available, out.logits, torch.full_like(out.logits, -1e9)).argmax(-1)
            departs.append((choice != 0)[deciding].numpy())
            y, has = switch_labels(batch.costs, batch.available, batch.continue_cost, loss.switch_margin)
            if out.termination_prob is not None and has.any():
                beta = out.termination_prob.gather(1, batch.running.clamp(min=0).unsqueeze(1)).squeeze(1)
                beta_right.append(((beta > 0.5) == (y > 0.5))[has].numpy())
                switch_share.append(y[has].numpy())
    agree_a, regret_a = np.concatenate(agree), np.concatenate(regret)
    first_a = np.concatenate(first)
    finite = np.isfinite(regret_a)
    beta_a = np.concatenate(beta_right) if beta_right else np.zeros(0, bool)
    y_a = np.concatenate(switch_share) if switch_share else np.zeros(0)
    return {
        "states": int(agree_a.size),
        "agreement": float(agree_a.mean()) if agree_a.size else math.nan,
        "regret_steps": float(regret_a[finite].mean()) if finite.any() else math.nan,
        "first_option_regret_steps": (float(first_a[np.isfinite(first_a)].mean())
                                      if np.isfinite(first_a).any() else math.nan),
        "departures": float(np.concatenate(departs).mean()) if agree_a.size else math.nan,
        "unlabelled_choices": float(1 - finite.mean()) if finite.size else math.nan,
        "termination_states": int(beta_a.size),
        "termination_accuracy": float(beta_a.mean()) if beta_a.size else math.nan,
        "teacher_switch_share": float(y_a.mean()) if y_a.size else math.nan,
    }


def _new_model(config: ImitationConfig, run: RunConfig) -> torch.nn.Module:
    agent = config.agent_config()
    spec = network_spec(run, options=True, features=True)
    torch.manual_seed(config.seed)
    return build_network(agent, *spec)


def _save(path: Path, model: torch.nn.Module, document: dict[str, Any], updates: int, workers: int) -> None:
    save_checkpoint(path, agent="oi", config=document, model=model.state_dict(), optimizer={},
                    counters={"frames": 0, "updates": updates, "episodes": [0] * workers})


def _check_settings(folder: Path, config: ImitationConfig) -> dict[str, Any]:
    """The folder's ``imitation.json`` (new where none): refuses other settings. Settings added
    since the folder was written count as their defaults (a folder without ``departure_weight``
    was trained unweighted)."""
    path = folder / IMITATION_FILE
    if not path.is_file():
        return {"settings": config.to_dict(), "iterations": []}
    try:
        record = json.loads(path.read_text())
        settings = record["settings"]
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise CheckpointError(f"{str(path)!r} is malformed: {err}") from err
    mine = json.loads(json.dumps(config.to_dict()))
    if isinstance(settings, dict):
        defaults = json.loads(json.dumps(ImitationConfig().to_dict()))
        settings = {**{k: v for k, v in defaults.items() if k != "loss"}, **settings}
        if isinstance(settings.get("loss"), dict):
            settings["loss"] = {**defaults["loss"], **settings["loss"]}
    if settings != mine:
        changed = sorted(k for k in set(settings) | set(mine) if settings.get(k) != mine.get(k))
        raise ConfigError(f"{str(folder)!r} holds an imitation run with other settings "
                          f"({', '.join(changed)}); give the same settings to go on, or another --out")
    return dict(record)


def train_imitation(config: ImitationConfig, out: str | Path, *, show_progress: bool = True,
                    log: Callable[[str], None] | None = None, teacher: TeacherLike | None = None
                    ) -> dict[str, Any]:
    """Run (or finish) the imitation of the teacher into the run folder ``out``.

    ``teacher``: another teacher than :class:`oi.explorers.teacher.Teacher` with the config's
    ``k`` and ``slack`` (its ``k`` must be the config's).

    Returns:
        ``imitation.json``'s content: the settings and one record per iteration (labelled
        states, labelling seconds and simulated steps, the learner's training episodes against
        the best classic explorer's from the same house and start, the fit, and how well the
        previous iteration's network imitated the states it visited).
    """
    from tqdm import tqdm

    torch.set_num_threads(1)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    record = _check_settings(folder, config)
    run = config.run_config()
    agent = config.agent_config()
    document = {**config_document(agent, run), "imitation": config.to_dict()}
    capped = dataclasses.replace(run, env_kwargs={**run.env_kwargs, "max_steps": config.max_steps})
    write_json(folder / "config.json", document)
    if teacher is None:
        teacher = config.teacher()
    elif teacher.k != config.k:
        raise ConfigError(f"the teacher labels {teacher.k} targets; this run's options are "
                          f"{targets_library(config.k, config.ranking)}")
    model = _new_model(config, run)
    say = log if log is not None else (lambda line: None)
    iterations: list[dict[str, Any]] = list(record["iterations"])
    for iteration in range(config.dagger_iterations + 1):
        weights = folder / "weights" / f"iter-{iteration:02d}.pt"
        data = folder / "data" / f"iter-{iteration:02d}"
        learner = iteration > 0
        settings = CollectSettings(
            mid_route_rate=config.mid_route_rate, switch_margin=config.loss.switch_margin,
            teacher_share=config.teacher_share if learner else 1.0, greedy=config.greedy_rollouts,
            gamma=config.gamma)
        houses = config.teacher_houses if not learner and config.teacher_houses else config.houses
        bar = tqdm(total=houses, desc=f"iteration {iteration}: labelling", unit="house",
                   disable=not show_progress)
        began = time.perf_counter()
        for j in range(houses):
            path = shard_path(data, j)
            if not path.is_file():
                seed = episode_seed(config.seed, iteration, j)
                rows, episode = collect_episode(capped, teacher, seed, settings,
                                                model=model if learner else None,
                                                agent=agent if learner else None)
                write_shard(path, rows, episode)
            else:
                _, episode = read_shard(path)
            bar.set_postfix(labels=episode["labels"], steps=episode["steps"],
                            classic=episode["classic_steps"])
            bar.update(1)
        bar.close()
        collect_seconds = time.perf_counter() - began
        fresh, episodes = read_dataset([data])
        visited = imitation_figures(model, fresh, config.loss) if learner else None
        if weights.is_file():
            state = load_checkpoint(weights, expected_agent="oi")
            model.load_state_dict(state["model"])
            model.eval()
        else:
            rows, _ = read_dataset([folder / "data" / f"iter-{i:02d}" for i in range(iteration + 1)])
            bar = tqdm(total=config.epochs, desc=f"iteration {iteration}: training", unit="epoch",
                       disable=not show_progress)

            def on_epoch(epoch: int, means: dict[str, float], bar: Any = bar) -> None:
                bar.set_postfix(loss=f"{means['imitation/total_loss']:.3f}")
                bar.update(1)

            began_fit = time.perf_counter()
            means = fit(model, rows, config.loss, epochs=config.epochs, batch_size=config.batch_size,
                        learning_rate=config.learning_rate, weight_decay=config.weight_decay,
                        seed=config.seed * 1000 + iteration,
                        on_epoch=on_epoch)
            bar.close()
            fitted = imitation_figures(model, rows, config.loss)
            _save(weights, model, document, iteration, run.workers)
            iterations = [r for r in iterations if r["iteration"] != iteration]
            iterations.append(_iteration_record(iteration, episodes, collect_seconds, len(rows["kind"]),
                                                means, fitted, visited, time.perf_counter() - began_fit))
            iterations.sort(key=lambda r: r["iteration"])
            write_json(folder / IMITATION_FILE, {"settings": config.to_dict(), "iterations": iterations})
            say(_describe(next(r for r in iterations if r["iteration"] == iteration)))
        _save(RunFolder(folder).checkpoint, model, document, iteration, run.workers)
    return {"settings": config.to_dict(), "iterations": iterations}


def _iteration_record(iteration: int, episodes: list[dict[str, Any]], collect_seconds: float, rows: int,
                      means: dict[str, float], fitted: dict[str, float], visited: dict[str, float] | None,
                      fit_seconds: float) -> dict[str, Any]:
    labels = sum(int(e["labels"]) for e in episodes)
    paired = [(e["steps"], e["classic_steps"]) for e in episodes if e["success"] and e["classic_steps"] > 0]
    return {
        "iteration": iteration,
        "acting": "teacher" if iteration == 0 else "learner",
        "episodes": len(episodes),
        "success_rate": float(np.mean([bool(e["success"]) for e in episodes])),
        "mean_steps": float(np.mean([e["steps"] for e in episodes])),
        "shorter_than_classic": float(np.mean([1 - a / b for a, b in paired])) if paired else None,
        "labels": labels,
        "label_seconds": float(sum(e["label_seconds"] for e in episodes)),
        "seconds_per_label": float(sum(e["label_seconds"] for e in episodes) / max(labels, 1)),
        "simulated_steps": int(sum(e["simulated_steps"] for e in episodes)),
        "collect_seconds": collect_seconds,
        "departures": int(sum(e["departures"] for e in episodes)),
        "interruptions": int(sum(e["interruptions"] for e in episodes)),
        "dataset_states": rows,
        "fit_seconds": fit_seconds,
        "fit_losses": means,
        "fit": fitted,
        "visited_before_training": visited,
    }


def _describe(r: dict[str, Any]) -> str:
    shorter = r["shorter_than_classic"]
    vs = "-" if shorter is None else f"{100 * shorter:+.1f}%"
    line = (f"iteration {r['iteration']} ({r['acting']} acting): {r['episodes']} houses, success "
            f"{r['success_rate']:.0%}, {r['mean_steps']:.0f} steps ({vs} against the classic), {r['labels']} "
            f"labels at {r['seconds_per_label']:.2f} s; {r['dataset_states']} states in all; fit: agreement "
            f"{r['fit']['agreement']:.2f}, regret {r['fit']['regret_steps']:.2f} steps per decision "
            f"(the first option's {r['fit']['first_option_regret_steps']:.2f})")
    if r["visited_before_training"]:
        v = r["visited_before_training"]
        line += (f"; on its own states before training: agreement {v['agreement']:.2f}, "
                 f"regret {v['regret_steps']:.2f} (the first option's {v['first_option_regret_steps']:.2f})")
    return line
