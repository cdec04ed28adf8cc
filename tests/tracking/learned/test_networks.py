import numpy as np
import torch

from freemotion.tracking.learned.features import HM_DIM, OBS_DIM, TARGET_EXTRA
from freemotion.tracking.learned.networks import (
    ACTION_DIM,
    MoEDecoder,
    Policy,
    Posterior,
    Prior,
    WorldModel,
    kl_divergence,
)


def _grads_everywhere(module: torch.nn.Module) -> bool:
    return all(p.grad is not None and torch.isfinite(p.grad).all() and p.grad.abs().sum() > 0
               for p in module.parameters())


def test_prior_posterior_decoder_world_model_shapes_and_gradients(tiny_model):
    b = 5
    obs, tgt = torch.randn(b, OBS_DIM), torch.randn(b, OBS_DIM + TARGET_EXTRA)
    hm = torch.randn(b, HM_DIM)
    prior, post = Prior(tiny_model), Posterior(tiny_model)
    dec, wm = MoEDecoder(tiny_model), WorldModel(tiny_model)
    mu = prior(obs)
    res = post(obs, tgt, hm)
    assert mu.shape == res.shape == (b, tiny_model.latent)
    a = dec(obs, mu + res)
    assert a.shape == (b, ACTION_DIM)
    d = wm(obs, a, hm)
    assert d.shape == (b, 24, 6)
    (d.square().mean() + kl_divergence(res, 0.3).mean()).backward()
    for m in (prior, post, dec, wm.net):
        assert _grads_everywhere(m), type(m).__name__


def test_decoder_blends_experts_by_the_gate(tiny_model):
    dec = MoEDecoder(tiny_model)
    x = torch.randn(3, OBS_DIM)
    z = torch.randn(3, tiny_model.latent)
    with torch.no_grad():
        # With a gate that always picks expert 0, the output is expert 0's MLP alone.
        dec.gate[-1].weight.zero_()
        dec.gate[-1].bias.copy_(torch.tensor([50.0] + [0.0] * (tiny_model.experts - 1)))
        out = dec(x, z)
        h = torch.cat([x, z], -1)
        for i, (w, b, ln) in enumerate(zip(dec.weights, dec.biases, dec.norms, strict=True)):
            h = ln(h) @ w[0] + b[0]
            if i < len(dec.weights) - 1:
                h = torch.nn.functional.elu(h)
    assert torch.allclose(out, h, atol=1e-5)


def test_world_model_loss_falls_on_a_tiny_dataset(tiny_model, tiny_train, tasks):
    from freemotion.tracking.learned.collect import Episode, run_episodes
    from freemotion.tracking.learned.train import Trainer

    tr = Trainer(tasks[:1], tiny_model, tiny_train, seed=1)
    res = run_episodes(tr.policy, tr.tasks, [Episode(0, s, 8) for s in (0, 4, 8)], noise=0.05)
    for r in res:
        tr.buffer.add(r)
    tr.fit_normalizers()
    tr.rng = np.random.default_rng(0)
    first = np.mean([tr.world_step() for _ in range(3)])
    for _ in range(150):
        tr.world_step()
    last = np.mean([tr.world_step() for _ in range(3)])
    assert last < 0.75 * first


def test_policy_step_changes_only_the_policy(tiny_model, tiny_train, tasks):
    from freemotion.tracking.learned.collect import Episode, run_episodes
    from freemotion.tracking.learned.train import Trainer

    tr = Trainer(tasks, tiny_model, tiny_train, seed=2)
    for r in run_episodes(tr.policy, tr.tasks, [Episode(0, 0, 6), Episode(1, 2, 6)]):
        tr.buffer.add(r)
    tr.fit_normalizers()
    wm0 = {k: v.clone() for k, v in tr.world.state_dict().items()}
    p0 = [p.clone() for p in tr.policy.decoder.parameters()]
    loss, track, kl = tr.policy_step()
    assert np.isfinite([loss, track, kl]).all()
    assert all(torch.equal(v, tr.world.state_dict()[k]) for k, v in wm0.items())
    assert any(not torch.equal(a, b)
               for a, b in zip(p0, tr.policy.decoder.parameters(), strict=True))
    assert all(p.requires_grad for p in tr.world.parameters())


def test_policy_container_round_trips_its_state(tiny_model):
    a, b = Policy(tiny_model), Policy(tiny_model)
    b.load_state_dict(a.state_dict())
    x = torch.randn(2, OBS_DIM)
    assert torch.equal(a.decode(x, torch.zeros(2, tiny_model.latent)),
                       b.decode(x, torch.zeros(2, tiny_model.latent)))
