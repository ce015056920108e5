"""The network of Sec. IV-B: three convolutions, a 512-unit layer, then the heads of each agent.

Torso (the paper's list, items 1-4) on an image observation scaled to ``[0, 1]``; on the paper's
80x80 patch::

    conv 8x8, 32 channels, stride 4  -> 32 x 19 x 19
    conv 4x4, 64 channels, stride 2  -> 64 x 8 x 8
    conv 3x3, 64 channels, stride 1  -> 64 x 6 x 6
    fully connected, 512 units

Any image works: ``uint8`` observations of shape ``(H, W)`` (one channel) or ``(C, H, W)``
(channel first, as Gymnasium's image conventions and Stable-Baselines3 expect), with ``H`` and
``W`` at least :data:`MIN_SIDE` so that the three convolutions fit.

each followed by a ReLU (the paper is silent on activations; ReLU as in A3C). Heads (item 5):

* :class:`ActorCriticNet`: policy logits over the 4 moves and a value ``V(s)``.
* :class:`OptionInterruptionNet`: meta-policy logits over the ``n`` options (``π_Ω``), a value
  ``V_Ω(s)``, and ``n`` sigmoid termination heads ``β_ω(s)``. Two kinds of option heads
  (``heads``): ``"per_option"``, the paper's fixed heads, one output per option index; or
  ``"scored"`` (:class:`OptionScorer`): the options describe themselves (``φ_ω``, float
  ``[B, n, d]``) and one small network scores each from the torso's embedding ``h`` and its
  description, with weights shared across options::

      logit_ω = f_θ([h, φ_ω])           π_Ω(ω|s) = softmax over the available ω   (Eq. 6)
      β_ω(s)  = σ(g_ϑ([h, φ_ω]))                                                  (Eq. 7)

  so the same weights serve any number of options and any order of them (permuting the
  options permutes the logits and the β).

Every network's ``forward`` takes ``(observation, features)``; ``features`` is None for the
per-option heads and AC (they ignore it) and required by the scored heads.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

#: Side of the square observation patch of Sec. IV-B.
OBSERVATION_SIZE = 80
#: The smallest image side the paper's three convolutions fit.
MIN_SIDE = 36
#: Kinds of option heads of :class:`OptionInterruptionNet`.
HEADS = ("per_option", "scored")


class HeadsOutput(NamedTuple):
    """What a forward pass returns (for AC, ``termination_prob`` is None).

    Attributes:
        logits: ``[B, n]``: unmasked logits of π (AC, over moves) or π_Ω (OI, over options).
        value: ``[B]``: ``V(s)``.
        termination_prob: ``[B, n]``: ``β_ω(s)`` for every option ω, or None.
    """

    logits: torch.Tensor
    value: torch.Tensor
    termination_prob: torch.Tensor | None


def image_shape(observation_shape: tuple[int, ...]) -> tuple[int, int, int]:
    """``(C, H, W)`` of an observation space's shape ``(H, W)`` or ``(C, H, W)``.

    Raises:
        ConfigError: not an image, or smaller than :data:`MIN_SIDE` on a side.
    """
    from oi.errors import ConfigError

    shape = tuple(int(s) for s in observation_shape)
    if len(shape) == 2:
        shape = (1, *shape)
    if len(shape) != 3 or min(shape[1:]) < MIN_SIDE or shape[0] < 1:
        raise ConfigError(
            f"the deep agents need image observations of shape (H, W) or (C, H, W) with H, W >= "
            f"{MIN_SIDE} (channel first), got {observation_shape}"
        )
    return shape  # type: ignore[return-value]


class ConvTorso(nn.Module):
    """Items 1-4 of the paper's network: ``uint8[B, C, H, W]`` (or ``[B, H, W]``) to
    ``float[B, 512]``.

    Args:
        observation_shape: ``(H, W)`` or ``(C, H, W)`` of one observation (the paper: 80x80).
    """

    def __init__(self, observation_shape: tuple[int, ...] = (OBSERVATION_SIZE, OBSERVATION_SIZE)
                 ) -> None:
        super().__init__()
        self.observation_shape = tuple(int(s) for s in observation_shape)
        channels, height, width = image_shape(self.observation_shape)
        self.convs = nn.Sequential(
            nn.Conv2d(channels, 32, kernel_size=8, stride=4),
            nn.ReLU(),
            nn.Conv2d(32, 64, kernel_size=4, stride=2),
            nn.ReLU(),
            nn.Conv2d(64, 64, kernel_size=3, stride=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            flat = int(self.convs(torch.zeros(1, channels, height, width)).shape[1])
        self.fc = nn.Sequential(nn.Linear(flat, 512), nn.ReLU())

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        """Features of a batch of observations (any integer or float dtype, values in 0..255)."""
        if tuple(observation.shape[1:]) != self.observation_shape:
            raise ValueError(
                f"expected observations of shape [B, {', '.join(map(str, self.observation_shape))}], "
                f"got {tuple(observation.shape)}"
            )
        x = observation.float() / 255.0
        if x.dim() == 3:
            x = x.unsqueeze(1)
        # the layers' own operations called directly (the same arithmetic as the modules, without
        # their per-call dispatch: a deployed episode runs one forward pass per step)
        for conv in self._conv_layers:
            x = torch.relu(F.conv2d(x, conv.weight, conv.bias, conv.stride))
        fc = self._fc_layer
        return torch.relu(F.linear(x.flatten(1), fc.weight, fc.bias))

    @property
    def _conv_layers(self) -> tuple[nn.Conv2d, ...]:
        return (self.convs[0], self.convs[2], self.convs[4])  # type: ignore[return-value]

    @property
    def _fc_layer(self) -> nn.Linear:
        return self.fc[0]  # type: ignore[return-value]


class ActorCriticNet(nn.Module):
    """The AC network: policy over the primitive moves and a value head."""

    def __init__(self, n_actions: int = 4,
                 observation_shape: tuple[int, ...] = (OBSERVATION_SIZE, OBSERVATION_SIZE)) -> None:
        super().__init__()
        self.torso = ConvTorso(observation_shape)
        self.policy = nn.Linear(512, n_actions)
        self.value = nn.Linear(512, 1)
        _init_heads(self.policy, self.value)

    @property
    def n_choices(self) -> int:
        """Size of the policy head."""
        return int(self.policy.out_features)

    def state_value(self, observation: torch.Tensor) -> torch.Tensor:
        """``[B]``: ``V(s)`` alone (bootstrapping needs no option features)."""
        return self.value(self.torso(observation)).squeeze(-1)  # type: ignore[no-any-return]

    def forward(self, observation: torch.Tensor, features: torch.Tensor | None = None) -> HeadsOutput:
        """Policy logits and value of each observation (``features`` is not read)."""
        h = self.torso(observation)
        return HeadsOutput(self.policy(h), self.value(h).squeeze(-1), None)


def symlog(x: torch.Tensor) -> torch.Tensor:
    """``sign(x) log(1 + |x|)``: option features in their own units (metres, counts) squashed to
    a range a small network takes, without statistics to keep (DreamerV3's input transform)."""
    return torch.sign(x) * torch.log1p(torch.abs(x))


class OptionScorer(nn.Module):
    """A small network ``f([h, φ_ω]) -> R`` applied to every option with the same weights.

    One hidden layer of ``hidden`` ReLU units on the concatenation of the embedding ``h`` and
    the option's features ``φ_ω`` (squashed by :func:`symlog` before they come here, once for
    both scorers); the first layer is split in its ``h`` and ``φ`` parts, so ``h``'s part is
    computed once per state, not once per option.

    Args:
        n_features: ``d``.
        hidden: Hidden units.
        embedding: Size of ``h``.
    """

    def __init__(self, n_features: int, hidden: int = 64, embedding: int = 512) -> None:
        super().__init__()
        self.n_features = int(n_features)
        self.state = nn.Linear(embedding, hidden)
        self.option = nn.Linear(self.n_features, hidden, bias=False)
        self.out = nn.Linear(hidden, 1)

    def forward(self, h: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """``[B, n]``: the score of each option, from ``h`` ``[B, embedding]`` and the squashed
        ``features`` ``[B, n, d]``."""
        state, option, out = self.state, self.option, self.out
        hidden = torch.relu(F.linear(h, state.weight, state.bias).unsqueeze(1)
                            + F.linear(features, option.weight))
        return F.linear(hidden, out.weight, out.bias).squeeze(-1)


class OptionInterruptionNet(nn.Module):
    """The Option-Interruption network: meta-policy π_Ω, value V_Ω and termination heads β_ω.

    Args:
        n_options: ``n`` (per-option heads: the size of the heads; scored heads serve any
            number, this one is recorded only).
        observation_shape: One observation's shape.
        initial_termination: ``β_ω`` everywhere at the start.
        option_prior: Per-option heads: logits added to the meta-policy at the start.
        heads: ``"per_option"`` (the paper's) or ``"scored"`` (see the module docstring).
        n_features: ``d`` of the options' features (scored heads).
        hidden: Hidden units of each scorer (scored heads).

    Raises:
        ConfigError: an unknown ``heads``; scored heads without features (``n_features`` 0) or
            with an ``option_prior`` (a prior over option indices means nothing to heads that
            do not know indices); a prior of the wrong length.
    """

    def __init__(self, n_options: int = 4,
                 observation_shape: tuple[int, ...] = (OBSERVATION_SIZE, OBSERVATION_SIZE), *,
                 initial_termination: float = 0.5, option_prior: tuple[float, ...] = (),
                 heads: str = "per_option", n_features: int = 0, hidden: int = 64) -> None:
        super().__init__()
        from oi.errors import ConfigError

        if heads not in HEADS:
            raise ConfigError(f"heads must be one of {list(HEADS)}, got {heads!r}")
        self.heads = heads
        self.n_options = int(n_options)
        termination_bias = math.log(initial_termination / (1 - initial_termination))
        self.torso = ConvTorso(observation_shape)
        if heads == "scored":
            if n_features < 1:
                raise ConfigError("scored heads score options by their features, and these options "
                                  "have none (give the option set feature_names and each option "
                                  "features), or use heads='per_option'")
            if option_prior:
                raise ConfigError("option_prior gives logits per option index; scored heads have no "
                                  "per-index logits (describe the preferred option in its features)")
            self.value = nn.Linear(512, 1)
            self.meta_policy_scorer = OptionScorer(n_features, hidden)
            self.termination_scorer = OptionScorer(n_features, hidden)
            _init_heads(self.meta_policy_scorer.out, self.value)
            nn.init.zeros_(self.termination_scorer.out.weight)
            nn.init.constant_(self.termination_scorer.out.bias, termination_bias)
            return
        self.meta_policy = nn.Linear(512, n_options)
        self.value = nn.Linear(512, 1)
        self.termination = nn.Linear(512, n_options)
        _init_heads(self.meta_policy, self.value)
        # β_ω starts at initial_termination everywhere (the paper: sigmoid(0) = 0.5, no prior for
        # or against interrupting).
        nn.init.zeros_(self.termination.weight)
        nn.init.constant_(self.termination.bias, termination_bias)
        if option_prior:
            if len(option_prior) != n_options:
                from oi.errors import ConfigError

                raise ConfigError(f"option_prior has {len(option_prior)} logits for {n_options} options; "
                                  "expected one per option (or none)")
            with torch.no_grad():
                self.meta_policy.bias.copy_(torch.tensor(option_prior, dtype=torch.float32))

    @property
    def n_choices(self) -> int:
        """Number of options n (scored heads: the number it was built for)."""
        return self.n_options

    def state_value(self, observation: torch.Tensor) -> torch.Tensor:
        """``[B]``: ``V_Ω(s)`` alone (a function of the embedding only, whatever the heads)."""
        return self.value(self.torso(observation)).squeeze(-1)  # type: ignore[no-any-return]

    def forward(self, observation: torch.Tensor, features: torch.Tensor | None = None) -> HeadsOutput:
        """Meta-policy logits, value and termination probabilities of each observation.

        Args:
            observation: ``[B, ...]`` observations.
            features: ``float[B, n, d]``: the options' features (scored heads; not read by the
                per-option heads).
        """
        return self.head_outputs(self.torso(observation), features)

    def head_outputs(self, h: torch.Tensor, features: torch.Tensor | None = None) -> HeadsOutput:
        """The heads on the torso's embedding ``h`` ``[B, 512]`` (see :meth:`forward`)."""
        if self.heads == "scored":
            d = self.meta_policy_scorer.n_features
            if features is None:
                raise ValueError("scored heads need the options' features: forward(observation, features)")
            if features.dim() != 3 or features.shape[0] != h.shape[0] or features.shape[2] != d:
                raise ValueError(f"expected option features of shape [{h.shape[0]}, n, {d}], "
                                 f"got {tuple(features.shape)}")
            x = symlog(features.float())
            return HeadsOutput(
                self.meta_policy_scorer(h, x),
                self.value(h).squeeze(-1),
                torch.sigmoid(self.termination_scorer(h, x)),
            )
        return HeadsOutput(
            self.meta_policy(h),
            self.value(h).squeeze(-1),
            torch.sigmoid(self.termination(h)),
        )


def actor_critic_network(config: Any, n_choices: int = 4,
                         observation_shape: tuple[int, ...] = (OBSERVATION_SIZE, OBSERVATION_SIZE),
                         n_features: int = 0) -> ActorCriticNet:
    """The AC baseline's network: policy logits over ``n_choices`` moves and ``V(s)``
    (``config`` and ``n_features`` are not read)."""
    return ActorCriticNet(n_choices, observation_shape)


def option_interruption_network(config: Any, n_choices: int = 4,
                                observation_shape: tuple[int, ...] = (OBSERVATION_SIZE, OBSERVATION_SIZE),
                                n_features: int = 0) -> OptionInterruptionNet:
    """Option-Interruption's network over ``n_choices`` options. A config (None: the defaults)
    sets the initial termination probability, the meta-policy's prior (``initial_termination``,
    ``option_prior``) and the kind of heads (``heads``, ``score_hidden``; scored heads read
    ``n_features`` per option)."""
    settings: dict[str, Any] = {} if config is None else {
        "initial_termination": config.initial_termination, "option_prior": config.option_prior}
    if getattr(config, "heads", "per_option") == "scored":
        settings.update(heads="scored", n_features=n_features, hidden=config.score_hidden)
    return OptionInterruptionNet(n_choices, observation_shape, **settings)


def build_network(agent: Any, n_choices: int = 4,
                  observation_shape: tuple[int, ...] = (OBSERVATION_SIZE, OBSERVATION_SIZE),
                  n_features: int = 0) -> nn.Module:
    """The network of ``agent`` (``"ac"``: ``n_choices`` actions; ``"oi"``: ``n_choices`` options)
    for observations of ``observation_shape``: the ``build_network`` of its deep method in
    :mod:`oi.agents.registry`.

    ``agent`` is the agent's name (its config's defaults) or its config.

    Raises:
        ConfigError: no deep method of that name is registered.
    """
    from oi.agents.deep.config import deep_method

    method = deep_method(agent if isinstance(agent, str) else agent.agent)
    assert method.build_network is not None  # deep_method checks
    return method.build_network(None if isinstance(agent, str) else agent, n_choices, observation_shape,
                                n_features)


def example_features(model: nn.Module, batch: int) -> torch.Tensor | None:
    """Zero features of the shape ``model`` reads for ``batch`` states (None: it reads none), e.g.
    to time a forward pass."""
    if not isinstance(model, OptionInterruptionNet) or model.heads != "scored":
        return None
    device = next(model.parameters()).device
    return torch.zeros(batch, model.n_options, model.meta_policy_scorer.n_features, device=device)


def _init_heads(policy: nn.Linear, value: nn.Linear) -> None:
    # Small policy weights make the initial policy near uniform (as in A3C/PPO practice).
    nn.init.orthogonal_(policy.weight, gain=0.01)
    nn.init.zeros_(policy.bias)
    nn.init.orthogonal_(value.weight, gain=1.0)
    nn.init.zeros_(value.bias)
