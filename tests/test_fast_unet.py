"""The CPU re-layout of the U-Net computes what the U-Net computes."""

import pytest
import torch
import torch.nn.functional as F

from nicol_drake.learning.fast_unet import FastUnet1D, mish
from nicol_drake.learning.unet1d import ConditionalUnet1D

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::torch.jit.TracerWarning")


def _perturbed(unet: ConditionalUnet1D, seed: int) -> ConditionalUnet1D:
    """Every parameter (GroupNorm's affine and all biases included) away from its initial value."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in unet.parameters():
            p.add_(0.2 * torch.randn(p.shape, generator=g))
    return unet.eval()


@pytest.mark.parametrize("down_dims,kernel,groups,horizon", [
    ((16, 32), 5, 8, 16), ((8, 16, 32), 3, 4, 16), ((16, 32, 64), 5, 8, 8), ((16,), 5, 8, 6)])
def test_fast_unet_matches_the_unet(down_dims, kernel, groups, horizon):
    torch.manual_seed(0)
    unet = _perturbed(ConditionalUnet1D(8, 16, step_embed_dim=16, down_dims=down_dims, kernel_size=kernel,
                                        n_groups=groups), 1)
    fast = FastUnet1D(unet, horizon).eval()
    g = torch.Generator().manual_seed(2)
    with torch.no_grad():
        for batch in (1, 3, 32):
            x = torch.randn(batch, horizon, 8, generator=g)
            cond = torch.randn(batch, 16, generator=g)
            for t in (torch.randint(0, 100, (batch,), generator=g), torch.tensor([7])):
                want = unet(x, t.expand(batch), cond)
                got = fast(x, t, cond)
                assert got.shape == want.shape == (batch, horizon, 8)
                torch.testing.assert_close(got, want, atol=2e-5, rtol=1e-5)
                traced = torch.jit.trace(fast, (x, t, cond), check_trace=False)
                torch.testing.assert_close(traced(x, t, cond), want, atol=2e-5, rtol=1e-5)


def test_fast_unet_rejects_a_horizon_the_levels_cannot_halve():
    unet = ConditionalUnet1D(8, 16, step_embed_dim=16, down_dims=(16, 32, 64))
    with pytest.raises(ValueError, match="horizon"):
        FastUnet1D(unet, 6)


def test_mish_matches_torch():
    x = torch.cat([torch.linspace(-100, 100, 20001), torch.tensor([0.0, -0.0, 1e-8, -1e-8, 88.0, 1e4, -1e4])])
    torch.testing.assert_close(mish(x), F.mish(x), atol=1e-6, rtol=1e-6)


def _two_models():
    """Two tiny models with different weights, a batch of conditions, a seeded generator maker."""
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.model import KeypointDiffusionModel

    torch.manual_seed(0)
    config = ModelConfig(down_dims=(16, 32), step_embed_dim=16)
    model = KeypointDiffusionModel(config).eval()
    other = KeypointDiffusionModel(config).eval()
    _perturbed(other.unet, 3)
    start, goal = torch.zeros(4, 8), torch.full((4, 8), 0.3)
    return model, other, start, goal, lambda: torch.Generator().manual_seed(5)


def test_traces_follow_new_weights():
    """The re-layout copies the weights: loading others (or any in-place update) rebuilds it."""
    model, other, start, goal, g = _two_models()
    before = model.sample(start, goal, steps=2, generator=g(), traced=True)
    model.load_state_dict(other.state_dict())
    after = model.sample(start, goal, steps=2, generator=g(), traced=True)
    torch.testing.assert_close(after, other.sample(start, goal, steps=2, generator=g()), atol=1e-5, rtol=0)
    assert (after - before).abs().max() > 1e-3


def test_traces_follow_a_new_unet_and_replaced_parameters():
    """A U-Net swapped for another, or a parameter replaced by a new tensor (seen after eval()),
    is traced afresh; eval() alone keeps the traces."""
    model, other, start, goal, g = _two_models()
    before = model.sample(start, goal, steps=2, generator=g(), traced=True)
    traces = dict(model._traces)
    model.eval()
    model.sample(start, goal, steps=2, generator=g(), traced=True)
    assert dict(model._traces) == traces  # the same trace objects: nothing rebuilt
    model.unet = other.unet
    swapped = model.sample(start, goal, steps=2, generator=g(), traced=True)
    torch.testing.assert_close(swapped, other.sample(start, goal, steps=2, generator=g()), atol=1e-5, rtol=0)
    assert (swapped - before).abs().max() > 1e-3
    name, p = next(iter(model.unet.named_parameters()))
    module = model.unet.get_submodule(name.rpartition(".")[0])
    setattr(module, name.rpartition(".")[2], torch.nn.Parameter(p.detach() + 0.5))
    model.eval()
    replaced = model.sample(start, goal, steps=2, generator=g(), traced=True)
    torch.testing.assert_close(replaced, model.sample(start, goal, steps=2, generator=g()), atol=1e-5, rtol=0)
    assert (replaced - swapped).abs().max() > 1e-4
