"""GQ-CNN architectures and the fast LRN."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from rtg.errors import ConfigError
from rtg.grasp_net.models import (
    ARCHITECTURES,
    FastLRN,
    GQCNNConfig,
    build_model,
    config_from_dict,
    config_to_dict,
    model_flops,
)
from rtg.testing.references import lrn_reference


def _n_params(m: torch.nn.Module) -> int:
    return sum(p.numel() for p in m.parameters())


def test_gqcnn_2_0_matches_the_paper() -> None:
    m = build_model("gqcnn-2.0")
    n = _n_params(m)
    # Hand count: convs 3,200 + 102,464 + 36,928 + 36,928; fc 16,384*1024+1024; z fc 32; merge 1040*1024+1024; out 2050
    assert n == 3200 + 102464 + 2 * 36928 + (16384 * 1024 + 1024) + 32 + (1040 * 1024 + 1024) + 2050
    assert abs(n - 18.0e6) < 0.05e6
    convs = [l for l in m.features if isinstance(l, torch.nn.Conv2d)]
    assert [(c.kernel_size[0], c.out_channels) for c in convs] == [(7, 64), (5, 64), (3, 64), (3, 64)]
    kinds = [type(l).__name__ for l in m.features]
    assert kinds == ["Conv2d", "ReLU", "Conv2d", "ReLU", "FastLRN", "MaxPool2d", "Conv2d", "ReLU", "Conv2d", "ReLU",
                     "FastLRN"]
    assert m.fc_image.out_features == 1024 and m.fc_pose.out_features == 16 and m.out.out_features == 2
    out = m(torch.randn(3, 1, 32, 32), torch.randn(3, 1))
    assert out.shape == (3, 2) and out.dtype == torch.float32
    # MACs: conv1 1024*64*49, conv2 1024*64*64*25, conv3/4 256*64*64*9, fcs
    macs = 1024 * 64 * 49 + 1024 * 64 * 64 * 25 + 2 * 256 * 64 * 64 * 9 + 16384 * 1024 + 16 + 1040 * 1024 + 2048
    assert model_flops(m) == 2 * macs


def test_he_init_variance() -> None:
    torch.manual_seed(0)
    m = build_model("gqcnn-2.0")
    w = m.fc_image.weight
    assert w.std().item() == pytest.approx((2.0 / w.shape[1]) ** 0.5, rel=0.02)
    assert torch.all(m.fc_image.bias == 0)


@pytest.mark.parametrize("shape", [(2, 64, 8, 8), (3, 5, 4, 4), (1, 3, 2, 2)])
def test_fast_lrn_equals_reference_and_torch(shape) -> None:
    torch.manual_seed(0)
    x = torch.randn(*shape) * 30  # large activations make the normaliser matter
    alpha, beta, bias, r = 2e-5, 0.75, 1.0, 2
    fast = FastLRN(r, alpha, beta, bias)(x)
    ref = lrn_reference(x, r, alpha, beta, bias)
    # torch divides alpha by the window size: alpha_torch = alpha * (2r + 1)
    tor = F.local_response_norm(x, 2 * r + 1, alpha=alpha * (2 * r + 1), beta=beta, k=bias)
    assert (ref - x).abs().max() > 1e-3  # the normalisation is not a no-op here
    scale = ref.abs().clamp(min=1.0)  # float32 rounding is relative: compare |error| / max(|y|, 1)
    assert ((fast - ref).abs() / scale).max() <= 1e-6
    assert ((fast - tor).abs() / scale).max() <= 1e-6
    other = FastLRN(1, 1e-3, 0.5, 2.0)(x)
    assert torch.allclose(other, lrn_reference(x, 1, 1e-3, 0.5, 2.0), atol=1e-6, rtol=1e-6)


def test_fast_lrn_gradient_matches_reference() -> None:
    torch.manual_seed(1)
    x = (torch.randn(2, 7, 3, 3, dtype=torch.float64) * 20).requires_grad_()
    g = torch.randn(2, 7, 3, 3, dtype=torch.float64)
    (FastLRN()(x) * g).sum().backward()
    ga = x.grad.clone()
    x.grad = None
    (lrn_reference(x) * g).sum().backward()
    assert torch.allclose(ga, x.grad, atol=1e-10)


def test_registry_and_configs() -> None:
    assert {"gqcnn-2.0", "gqcnn-cpu"} <= set(ARCHITECTURES)
    cpu = build_model("gqcnn-cpu")
    assert _n_params(cpu) < _n_params(build_model("gqcnn-2.0")) / 50
    assert model_flops(cpu) < model_flops(build_model("gqcnn-2.0")) / 20
    for name, cfg in ARCHITECTURES.items():
        assert config_from_dict(config_to_dict(cfg)) == cfg, name
    with pytest.raises(ConfigError, match="arch"):
        build_model("resnet")
    with pytest.raises(ConfigError, match="pool"):
        GQCNNConfig(convs=((3, 8, 3, False),), fc_image=8, fc_pose=4, fc_merge=8)
    with pytest.raises(ConfigError, match="odd kernel"):
        GQCNNConfig(convs=((4, 8, 1, False),), fc_image=8, fc_pose=4, fc_merge=8)
