"""Storage of one rollout segment (T steps of B environments) and the batch it becomes."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from oi.agents.deep.actor import Choice
from oi.agents.deep.batch import Batch
from oi.learn.returns import option_returns


class Rollout:
    """Collects steps; :meth:`finish` turns them into a :class:`Batch`.

    Args:
        gamma: Discount factor γ.
        options: Whether option boundaries cut the returns (Option-Interruption) or not (AC).
    """

    def __init__(self, gamma: float, *, options: bool) -> None:
        self.gamma = gamma
        self.options = options
        self.observations: list[np.ndarray] = []
        self.choices: list[Choice] = []
        self.rewards: list[np.ndarray] = []
        self.terminals: list[np.ndarray] = []
        self.truncations: list[np.ndarray] = []
        self.final_values: list[np.ndarray | None] = []
        self.features: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self.choices)

    def add(
        self,
        observation: np.ndarray,
        choice: Choice,
        reward: np.ndarray,
        terminal: np.ndarray,
        truncated: np.ndarray,
        final_value: np.ndarray | None = None,
        features: np.ndarray | None = None,
    ) -> None:
        """Store one step of B environments.

        Args:
            observation: ``uint8[B, ...]``, ``s_t``.
            choice: The actor's choice at ``s_t`` (with the options available there).
            reward: ``float[B]`` rewards ``r_t``.
            terminal: ``bool[B]``: ``s_{t+1}`` is terminal (success).
            truncated: ``bool[B]``: the episode hit its step cap at ``s_{t+1}``.
            final_value: ``float[B]``: ``V`` of the final observation where truncated (else any).
            features: ``float32[B, n, d]``: the options' features at ``s_t`` (agents that read
                them; give them at every step or at none).
        """
        terminal = np.asarray(terminal, dtype=bool)
        self.observations.append(observation)
        self.choices.append(choice)
        self.rewards.append(np.asarray(reward, dtype=np.float32))
        self.terminals.append(terminal)
        self.truncations.append(np.asarray(truncated, dtype=bool) & ~terminal)
        self.final_values.append(None if final_value is None else np.asarray(final_value))
        if features is not None:
            self.features.append(np.asarray(features, dtype=np.float32))

    def finish(self, bootstrap_value: np.ndarray, device: torch.device | str = "cpu") -> Batch:
        """Stack the segment, bootstrapping with ``V(s_T)`` (``bootstrap_value``, ``[B]``)."""
        if not self.choices:
            raise ValueError("cannot finish an empty rollout")
        value = np.stack([c.value for c in self.choices]).astype(np.float32)
        v_tp1 = np.concatenate([value[1:], np.asarray(bootstrap_value, np.float32)[None]])
        truncated = np.stack(self.truncations)
        for t, final in enumerate(self.final_values):
            if final is not None and truncated[t].any():
                v_tp1[t] = np.where(truncated[t], final, v_tp1[t])
        start = np.stack([c.option_start for c in self.choices])
        if self.options:
            following = np.concatenate([start[1:], np.ones((1, start.shape[1]), dtype=bool)])
            option_end = following | truncated
        else:
            option_end = truncated
        discount = self.gamma * (~np.stack(self.terminals)).astype(np.float32)
        reward = np.stack(self.rewards)
        returns = option_returns(reward, discount, option_end, v_tp1).astype(np.float32)
        choice = np.stack([c.choice for c in self.choices]).astype(np.int64)
        if self.options:
            available = np.stack([c.available for c in self.choices])  # type: ignore[misc]
        else:
            available = np.ones((*choice.shape, 1), dtype=bool)

        def tensor(array: np.ndarray) -> torch.Tensor:
            return torch.from_numpy(np.ascontiguousarray(array)).to(device)

        if self.features and len(self.features) != len(self.choices):
            raise ValueError(f"features were given at {len(self.features)} of {len(self.choices)} steps; "
                             "give them at every step or at none")

        return Batch(
            observation=tensor(np.stack(self.observations)),
            available=tensor(available),
            choice=tensor(choice),
            option_start=tensor(start),
            reward=tensor(reward),
            discount=tensor(discount),
            option_end=tensor(option_end),
            v_tp1=tensor(v_tp1),
            returns=tensor(returns),
            features=tensor(np.stack(self.features)) if self.features else None,
        )


class SegmentCollector:
    """Acts in a batch of environments and hands back finished segments: the acting half of
    A2C, of an A3C worker and of any later runner (one implementation for all of them).

    Args:
        config: The agent's config.
        envs: The environments (their options run with them).
        actor: The actor (its running options and draws persist across segments).
        device: Where the network's input goes.
    """

    def __init__(self, config: Any, envs: Any, actor: Any, device: torch.device | str = "cpu") -> None:
        self.config = config
        self.envs = envs
        self.actor = actor
        self.device = torch.device(device)
        self.observation = envs.reset()
        self.available = envs.available
        self.features = envs.features
        self.option_finished = envs.option_finished.copy()

    def _tensor(self, array: np.ndarray | None) -> torch.Tensor | None:
        return None if array is None else torch.from_numpy(array).to(self.device)

    def collect(self, model: torch.nn.Module) -> tuple[Batch, list[Any]]:
        """``rollout_steps`` steps of every environment with ``model`` (no gradient).

        Returns:
            The segment as a :class:`Batch` (bootstrapped with ``V`` of the last state, returns
            computed) and the episodes that finished during it.
        """
        rollout = Rollout(self.config.gamma, options=self.config.uses_options)
        finished: list[Any] = []
        for _ in range(self.config.rollout_steps):
            with torch.inference_mode():
                out = model(torch.from_numpy(self.observation).to(self.device), self._tensor(self.features))
            choice = self.actor.act(out, self.available, self.option_finished)
            step = self.envs.step(choice)
            final_value = None
            if step.truncated.any():
                with torch.inference_mode():
                    final = torch.from_numpy(step.final_observation).to(self.device)
                    final_value = model.state_value(final).cpu().numpy()  # type: ignore[operator]
            rollout.add(self.observation, choice, step.reward, step.terminal, step.truncated,
                        final_value, self.features)
            for episode in step.finished:
                self.actor.episode_reset(episode.worker - self.envs.worker_offset)
                finished.append(episode)
            self.observation, self.available = step.observation, step.available
            self.features = step.features
            self.option_finished = step.option_finished
        with torch.inference_mode():
            bootstrap = model.state_value(  # type: ignore[operator]
                torch.from_numpy(self.observation).to(self.device)).cpu().numpy()
        return rollout.finish(bootstrap, self.device), finished
