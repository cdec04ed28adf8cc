"""The networks: learnable prior, posterior encoder, mixture-of-experts decoder, world model.

Shapes (B a batch; ``O`` = :data:`~freemotion.tracking.learned.features.OBS_DIM` = 387,
``H`` = 121 height-map values, ``Z`` the latent size, ``A`` = 69 PD targets):

* :class:`Prior` p(z | s_t): obs (B, O) → mean (B, Z). ELU layers with the input re-concatenated
  to every hidden layer's input (ControlVAE).
* :class:`Posterior` q(z | s_t, s̃_{t+1}, o_t): obs, target obs + target extras, height map →
  a residual (B, Z) added to the prior mean; both have the fixed std ``posterior_std``, so
  KL = ½‖residual‖² / std² (ControlVAE).
* :class:`MoEDecoder` p(a | s_t, z_t): ``experts`` MLPs whose *weights* are blended per sample by
  a softmax gate (an MLP of ``gate_hidden`` × 2 on obs and z); the blend of linear layers is
  computed as the gated sum of the experts' outputs of that layer, which is the same thing.
  Layer norm on each layer's input.
* :class:`WorldModel` ω(s_{t+1} | s_t, a_t, o_t): obs, action, height map → per-body Δv, Δω in
  the heading frame (B, 24, 6), de-normalised with the data's statistics.

All inputs go through :class:`Normalizer` buffers (mean/std fitted on the first collected data
and saved with the networks).
"""

from __future__ import annotations

from itertools import pairwise

import torch
from torch import nn

from freemotion.tracking.learned.config import ModelConfig
from freemotion.tracking.learned.features import HM_DIM, N_BODIES, OBS_DIM, TARGET_EXTRA

ACTION_DIM = 69


class Normalizer(nn.Module):
    """Fixed affine normaliser ``(x - mean) / std`` (buffers, saved in the state dict)."""

    # Buffers (registered in __init__), declared for the type checker.
    mean: torch.Tensor
    std: torch.Tensor
    fitted: torch.Tensor

    def __init__(self, dim: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("std", torch.ones(dim))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    def fit(self, x: torch.Tensor, min_std: float = 1e-2) -> None:
        x = x.reshape(-1, self.mean.shape[0]).float()
        self.mean.copy_(x.mean(0))
        self.std.copy_(x.std(0).clamp_min(min_std))
        self.fitted.fill_(True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def inverse(self, y: torch.Tensor) -> torch.Tensor:
        return y * self.std + self.mean


def mlp(n_in: int, hidden: int, layers: int, n_out: int) -> nn.Sequential:
    mods: list[nn.Module] = []
    d = n_in
    for _ in range(layers):
        mods += [nn.Linear(d, hidden), nn.ELU()]
        d = hidden
    mods.append(nn.Linear(d, n_out))
    return nn.Sequential(*mods)


class Prior(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.layers = nn.ModuleList()
        d = OBS_DIM
        for _ in range(cfg.prior_layers):
            self.layers.append(nn.Linear(d, cfg.prior_hidden))
            d = cfg.prior_hidden + OBS_DIM
        self.out = nn.Linear(d, cfg.latent)

    def forward(self, obs_n: torch.Tensor) -> torch.Tensor:
        h = obs_n
        for layer in self.layers:
            h = torch.cat([nn.functional.elu(layer(h)), obs_n], dim=-1)
        return self.out(h)


class Posterior(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        n_in = OBS_DIM + OBS_DIM + TARGET_EXTRA + HM_DIM
        self.net = mlp(n_in, cfg.encoder_hidden, cfg.encoder_layers, cfg.latent)
        last = self.net[-1]
        assert isinstance(last, nn.Linear)
        with torch.no_grad():
            last.weight.mul_(0.1)  # start near the prior (small KL)

    def forward(self, obs_n: torch.Tensor, target_n: torch.Tensor, hm_n: torch.Tensor
                ) -> torch.Tensor:
        return self.net(torch.cat([obs_n, target_n, hm_n], dim=-1))


class MoEDecoder(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        n_in = OBS_DIM + cfg.latent
        k, hdim = cfg.experts, cfg.decoder_hidden
        self.gate = mlp(n_in, cfg.gate_hidden, 2, k)
        dims = [n_in] + [hdim] * cfg.decoder_layers + [ACTION_DIM]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        self.norms = nn.ModuleList()
        for i, (a, b) in enumerate(pairwise(dims)):
            w = torch.empty(k, a, b)
            for e in range(k):
                nn.init.kaiming_uniform_(w[e].T, a=5 ** 0.5)
            if i == len(dims) - 2:
                w.mul_(0.1)  # small initial actions
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(torch.zeros(k, b)))
            self.norms.append(nn.LayerNorm(a))

    def forward(self, obs_n: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        x = torch.cat([obs_n, z], dim=-1)
        g = torch.softmax(self.gate(x), dim=-1)  # B, K
        h = x
        last = len(self.weights) - 1
        for i, (w, b, ln) in enumerate(zip(self.weights, self.biases, self.norms, strict=True)):
            y = torch.einsum("bi,kio->bko", ln(h), w) + b  # B, K, out
            h = torch.einsum("bk,bko->bo", g, y)
            if i < last:
                h = nn.functional.elu(h)
        return h


class WorldModel(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.net = mlp(OBS_DIM + ACTION_DIM + HM_DIM, cfg.world_hidden, cfg.world_layers,
                       N_BODIES * 6)
        self.act_norm = Normalizer(ACTION_DIM)
        self.delta_norm = Normalizer(N_BODIES * 6)

    def forward(self, obs_n: torch.Tensor, action: torch.Tensor, hm_n: torch.Tensor
                ) -> torch.Tensor:
        """Per-body (B, 24, 6) Δv, Δω (heading frame) for normalised obs/hm and raw actions."""
        y = self.net(torch.cat([obs_n, self.act_norm(action), hm_n], dim=-1))
        return self.delta_norm.inverse(y).reshape(*y.shape[:-1], N_BODIES, 6)


class Policy(nn.Module):
    """Prior, posterior, decoder and the observation normalisers they share."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        self.obs_norm = Normalizer(OBS_DIM)
        self.target_norm = Normalizer(OBS_DIM + TARGET_EXTRA)
        self.hm_norm = Normalizer(HM_DIM)
        self.prior = Prior(cfg)
        self.posterior = Posterior(cfg)
        self.decoder = MoEDecoder(cfg)

    def latent(self, obs: torch.Tensor, target: torch.Tensor, hm: torch.Tensor
               ) -> tuple[torch.Tensor, torch.Tensor]:
        """Prior mean and posterior residual (raw, un-normalised inputs)."""
        o = self.obs_norm(obs)
        mu = self.prior(o)
        res = self.posterior(o, self.target_norm(target), self.hm_norm(hm))
        return mu, res

    def decode(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.obs_norm(obs), z)


def kl_divergence(residual: torch.Tensor, std: float) -> torch.Tensor:
    """(B,) KL between two Gaussians of std ``std`` whose means differ by ``residual``."""
    return 0.5 * (residual ** 2).sum(-1) / std ** 2
