"""Network sizes and training schedules of the ControlVAE-style tracker, in one place.

``paper`` is the FreeMotion paper's hyper-parameter table (supplementary Tab. "Hyperparameters"):
encoder 2 × 1024 ELU, decoder 3 × 512 ELU with 6 experts, world model 4 × 512 ELU, batch 512,
learning rates 1e-5 (policy) and 2e-3 (world model); the rest from ControlVAE's code (latent 64,
fixed posterior std 0.3, prior 3 × 512 with re-concatenated input, gate 64-64, 2048 transitions
per iteration, 8 + 8 mini-batches, rollouts of 8 (world model) and 24 (policy) steps, discount
0.95, KL weight 0.009 → 0.09, replay buffer 50 k).

``cpu`` is the configuration for a 2-core machine; its sizes were chosen by measurement (see
docs/tracking.md, "Choosing the cpu configuration"): smaller layers and batches give several
times more updates per minute, and with the policy learning rate raised to 1e-4 its tracking loss
falls faster in the minutes available; the architecture (experts, latent, rollout lengths,
discount, loss weights) is the paper's.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

from freemotion.errors import InputError

ActionMode = Literal["absolute", "residual", "feedforward"]
#: absolute: the decoder outputs PD targets (the paper's); residual: offsets to the reference's
#: targets; feedforward: offsets to the reference's targets plus the inverse-dynamics feed-forward
#: offsets the sampling tracker plans around (freemotion.tracking.feedforward).
ACTION_MODES: tuple[ActionMode, ...] = ("absolute", "residual", "feedforward")


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of the networks (hidden units per layer, layer counts)."""

    latent: int = 64
    posterior_std: float = 0.3
    prior_hidden: int = 512
    prior_layers: int = 3
    encoder_hidden: int = 1024
    encoder_layers: int = 2
    decoder_hidden: int = 512
    decoder_layers: int = 3
    experts: int = 6
    gate_hidden: int = 64
    world_hidden: int = 512
    world_layers: int = 4
    action_mode: ActionMode = "absolute"


@dataclass(frozen=True)
class LossWeights:
    """L1 weights of the observation parts (ControlVAE's), velocities scaled by the control
    period; ``root`` (world pelvis position, m) is an addition of ours so that global drift,
    which decides PHC-style success, is penalised too."""

    pos: float = 0.2
    rot: float = 0.1
    vel: float = 0.5
    avel: float = 0.5
    height: float = 1.2
    up: float = 3.0
    root: float = 0.5


@dataclass(frozen=True)
class TrainConfig:
    """Schedule of one training run (see the module docstring for the paper's numbers)."""

    transitions_per_iter: int = 2048
    collect_len: int = 48  # control steps per collected episode at most (2.4 s)
    action_noise: float = 0.05  # rad, added to collected actions
    prior_fraction: float = 0.4  # fraction of collected episodes acting from the prior
    buffer_size: int = 50_000
    world_batches: int = 8
    world_batch: int = 512
    world_rollout: int = 8
    policy_batches: int = 8
    policy_batch: int = 512
    policy_rollout: int = 24
    discount: float = 0.95
    world_lr: float = 2e-3
    policy_lr: float = 1e-5
    grad_clip: float = 1.0
    kl_start: float = 0.009
    kl_end: float = 0.09
    kl_ramp_iters: int = 2000
    action_reg: float = 0.01
    fail_distance: float = 0.5  # m, PHC's threshold (early termination)
    weights: LossWeights = field(default_factory=LossWeights)
    world_weights: LossWeights = field(default_factory=lambda: LossWeights(
        pos=1.0, rot=1.0, vel=1.0, avel=1.0, height=1.0, up=1.0, root=1.0))


PAPER_MODEL = ModelConfig()
PAPER_TRAIN = TrainConfig()
CPU_MODEL = ModelConfig(prior_hidden=256, encoder_hidden=256, decoder_hidden=256,
                        world_hidden=256)
CPU_TRAIN = TrainConfig(transitions_per_iter=512, world_batches=8, world_batch=128,
                        policy_batches=4, policy_batch=128, policy_lr=3e-5, buffer_size=20_000,
                        kl_ramp_iters=300)
#: Seconds-long smoke runs (tests, checking a setup); tracks nothing.
TINY_MODEL = ModelConfig(latent=8, prior_hidden=32, encoder_hidden=32, decoder_hidden=32,
                         world_hidden=32, gate_hidden=16)
TINY_TRAIN = TrainConfig(transitions_per_iter=48, collect_len=8, world_batches=2, world_batch=16,
                         world_rollout=4, policy_batches=2, policy_batch=8, policy_rollout=5,
                         buffer_size=500, policy_lr=1e-4)
#: Named configurations: (model, training schedule).
CONFIGS: dict[str, tuple[ModelConfig, TrainConfig]] = {
    "paper": (PAPER_MODEL, PAPER_TRAIN),
    "cpu": (CPU_MODEL, CPU_TRAIN),
    "tiny": (TINY_MODEL, TINY_TRAIN),
}


class ConfigError(InputError):
    """An unknown configuration name or action mode."""


def get_config(name: str, action_mode: str = "absolute") -> tuple[ModelConfig, TrainConfig]:
    """The named (model, train) configuration with ``action_mode`` set."""
    if name not in CONFIGS:
        raise ConfigError(f"unknown config {name!r}; configs are: {', '.join(CONFIGS)}")
    if action_mode not in ACTION_MODES:
        raise ConfigError(f"unknown action mode {action_mode!r}; modes are: "
                          f"{', '.join(ACTION_MODES)}")
    model, train = CONFIGS[name]
    return replace(model, action_mode=action_mode), train


def model_config_from_dict(d: dict) -> ModelConfig:
    return ModelConfig(**d)


def train_config_from_dict(d: dict) -> TrainConfig:
    d = dict(d)
    d["weights"] = LossWeights(**d.get("weights", {}))
    d["world_weights"] = LossWeights(**d.get("world_weights", {}))
    return TrainConfig(**d)


def to_dict(cfg: ModelConfig | TrainConfig) -> dict[str, Any]:
    return asdict(cfg)
