"""TSA formula and the ResNet-18 vision backbone: shapes, weight files, switches."""

import pytest
import torch
import torchvision
from safetensors.torch import save_file
from torchvision.ops.misc import FrozenBatchNorm2d

from models.common.vision import TemperatureScaledSpatialAttention, VisionBackbone, sinusoidal_positions_2d


def _hand_made() -> torch.Tensor:
    # (1, 2, 2, 3): channel max / mean differ per pixel, so the map is not constant.
    return torch.tensor(
        [[[[1.0, -2.0, 0.5], [3.0, 0.0, -1.0]], [[0.0, 4.0, -0.5], [1.0, 2.0, 2.0]]]], dtype=torch.float32
    )


def _set_conv(tsa: TemperatureScaledSpatialAttention, w_max: float, w_mean: float, bias: float) -> None:
    with torch.no_grad():
        tsa.conv.weight.zero_()
        c = tsa.conv.kernel_size[0] // 2
        tsa.conv.weight[0, 0, c, c] = w_max
        tsa.conv.weight[0, 1, c, c] = w_mean
        tsa.conv.bias.fill_(bias)


def test_tsa_alpha_zero_is_identity():
    f = torch.randn(2, 5, 4, 6)
    tsa = TemperatureScaledSpatialAttention()
    assert torch.equal(tsa(f), f)


def test_tsa_formula_on_hand_made_tensor():
    f = _hand_made()
    tsa = TemperatureScaledSpatialAttention(kernel_size=3, temperature=2.0, alpha_init=0.5)
    _set_conv(tsa, w_max=1.0, w_mean=-0.5, bias=0.25)  # 1x1 effective kernel: logits computed by hand below
    logits = 1.0 * f.amax(dim=1, keepdim=True) - 0.5 * f.mean(dim=1, keepdim=True) + 0.25
    expected = f + 0.5 * torch.tanh(logits / 2.0) * f
    torch.testing.assert_close(tsa(f), expected)
    # pixel (0, 0): max 1, mean 0.5 -> logit 1 - 0.25 + 0.25 = 1 -> 1 + 0.5 * tanh(0.5) * 1
    assert tsa(f)[0, 0, 0, 0].item() == pytest.approx(1 + 0.5 * torch.tanh(torch.tensor(0.5)).item())


def test_tsa_temperature_changes_the_map():
    f = _hand_made()
    maps = []
    for temperature in (0.5, 1.0, 4.0):
        tsa = TemperatureScaledSpatialAttention(kernel_size=3, temperature=temperature, alpha_init=1.0)
        _set_conv(tsa, 1.0, 1.0, 0.0)
        maps.append(tsa.attention_map(f))
    assert not torch.allclose(maps[0], maps[1]) and not torch.allclose(maps[1], maps[2])
    # A higher temperature flattens the map toward 0.
    assert maps[2].abs().max() < maps[1].abs().max() < maps[0].abs().max()


def test_tsa_alpha_learns_from_identity_start():
    tsa = TemperatureScaledSpatialAttention()
    tsa(torch.randn(2, 8, 5, 5)).pow(2).sum().backward()
    assert tsa.alpha.grad is not None and tsa.alpha.grad.abs() > 0


@pytest.mark.parametrize("shape", [(1, 3, 2, 2), (2, 512, 3, 4), (3, 64, 7, 5)])
def test_tsa_shared_module_any_shape(shape):
    tsa = TemperatureScaledSpatialAttention(alpha_init=0.3)
    out = tsa(torch.randn(shape))
    assert out.shape == shape


def test_tsa_rejects_even_kernel():
    with pytest.raises(ValueError, match="kernel_size"):
        TemperatureScaledSpatialAttention(kernel_size=4)


def test_backbone_shapes_96x128_random_init():
    torch.manual_seed(0)
    backbone = VisionBackbone(dim_model=64)
    tokens, pos = backbone(torch.randn(2, 3, 96, 128))
    assert tokens.shape == (2, 12, 64) and pos.shape == (1, 12, 64)
    assert torch.isfinite(tokens).all()
    assert {id(p) for p in backbone.backbone_parameters()} == {id(p) for p in backbone.trunk.parameters()}
    assert not any(p is backbone.proj.weight for p in backbone.backbone_parameters())


def test_backbone_under_cpu_bf16_autocast_runs_channels_last_and_stays_close_to_fp32():
    torch.manual_seed(0)
    backbone = VisionBackbone(dim_model=64).eval()
    seen = []
    backbone.trunk.register_forward_pre_hook(
        lambda _m, args: seen.append(args[0].is_contiguous(memory_format=torch.channels_last))
    )
    images = torch.rand(2, 3, 96, 128)
    with torch.no_grad():
        fp32, _ = backbone(images)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            bf16, _ = backbone(images)
    assert seen == [False, True]  # fp32 keeps the default layout; bf16 goes channels-last for oneDNN
    assert bf16.dtype == torch.bfloat16
    rel = (bf16.float() - fp32).norm() / fp32.norm()
    assert 0 < rel < 0.05, rel  # bf16 arithmetic (8-bit mantissa), not another function


def test_layer3_features_give_6x8_tokens_and_load_imagenet_files_without_layer4(tmp_path):
    torch.manual_seed(0)
    backbone = VisionBackbone(dim_model=64, feature_layer=3)
    tokens, pos = backbone(torch.randn(2, 3, 96, 128))
    assert tokens.shape == (2, 48, 64) and pos.shape == (1, 48, 64)
    assert not hasattr(backbone.trunk, "layer4") and backbone.proj.in_channels == 256
    # A full resnet18 file still loads: its layer3 weights land in the trunk, layer4's are simply not used.
    state = {k: v.clone() for k, v in torchvision.models.resnet18(weights=None).state_dict().items()}
    torch.save(state, tmp_path / "r18.pth")
    loaded = VisionBackbone(dim_model=64, weights=str(tmp_path / "r18.pth"), feature_layer=3)
    assert torch.equal(loaded.trunk.layer3[1].conv2.weight, state["layer3.1.conv2.weight"])
    with pytest.raises(ValueError, match="feature_layer"):
        VisionBackbone(dim_model=64, feature_layer=2)


def test_group_norm_trunk_normalises_what_frozen_batchnorm_passes_through():
    torch.manual_seed(0)
    group = VisionBackbone(dim_model=32, use_tsa=False, norm="group")
    norms = [m for m in group.trunk.modules() if isinstance(m, torch.nn.GroupNorm)]
    assert len(norms) == 20 and not any(isinstance(m, FrozenBatchNorm2d) for m in group.trunk.modules())
    assert {(m.num_groups, m.num_channels) for m in norms} == {(4, 64), (8, 128), (16, 256), (32, 512)}
    frozen = VisionBackbone(dim_model=32, use_tsa=False)
    x = torch.randn(2, 3, 64, 96)
    with torch.no_grad():
        # conv1 has no bias: frozen (identity) BatchNorm lets a brighter image give larger features, GroupNorm's
        # per-sample statistics undo the scale at the first norm, so the features are the same.
        assert not torch.allclose(frozen.trunk(3 * x), frozen.trunk(x), atol=1e-3)
        torch.testing.assert_close(group.trunk(3 * x), group.trunk(x), rtol=1e-3, atol=1e-3)  # GroupNorm eps
        # Per-sample statistics: a sample's features do not depend on the rest of its batch.
        torch.testing.assert_close(group.trunk(x)[:1], group.trunk(x[:1]), rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="norm='batch'"):
        VisionBackbone(dim_model=32, norm="batch")


def test_group_norm_trunk_loads_a_batchnorm_file_without_its_running_statistics(tmp_path):
    torch.manual_seed(1)
    state = {k: v.clone() for k, v in torchvision.models.resnet18(weights=None).state_dict().items()}
    with torch.no_grad():
        state["layer2.0.bn1.weight"].uniform_(0.5, 1.5)
    torch.save(state, tmp_path / "r18.pth")
    backbone = VisionBackbone(dim_model=32, weights=str(tmp_path / "r18.pth"), norm="group")
    assert torch.equal(backbone.trunk.layer2[0].bn1.weight, state["layer2.0.bn1.weight"])
    assert torch.equal(backbone.trunk.layer4[1].conv2.weight, state["layer4.1.conv2.weight"])
    assert not any(k.endswith("running_mean") for k in backbone.state_dict())


def test_positions_distinct_and_bounded():
    pos = sinusoidal_positions_2d(3, 4, 32)
    assert pos.shape == (1, 12, 32) and pos.abs().max() <= 1
    assert torch.cdist(pos[0], pos[0]).add(torch.eye(12) * 10).min() > 1e-3  # every cell gets its own code


@pytest.mark.parametrize("suffix", [".pth", ".safetensors"])
def test_backbone_loads_local_resnet18_file(tmp_path, suffix):
    torch.manual_seed(1)
    state = torchvision.models.resnet18(weights=None).state_dict()
    state = {k: v.clone() for k, v in state.items()}
    with torch.no_grad():
        state["bn1.running_mean"].uniform_(-1, 1)  # something a fresh init would not have
    path = tmp_path / f"resnet18{suffix}"
    if suffix == ".pth":
        torch.save(state, path)
    else:
        save_file({k: v.contiguous() for k, v in state.items()}, str(path))
    backbone = VisionBackbone(dim_model=32, weights=str(path))
    torch.testing.assert_close(backbone.trunk.conv1.weight, state["conv1.weight"], rtol=0, atol=0)
    torch.testing.assert_close(backbone.trunk.bn1.running_mean, state["bn1.running_mean"], rtol=0, atol=0)
    torch.testing.assert_close(backbone.trunk.layer4[1].conv2.weight, state["layer4.1.conv2.weight"], rtol=0, atol=0)


def test_backbone_bad_weights(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        VisionBackbone(dim_model=32, weights=str(tmp_path / "nope.pth"))
    bad = tmp_path / "bad.pth"
    torch.save({"conv1.weight": torch.zeros(64, 3, 7, 7)}, bad)
    with pytest.raises(ValueError, match="missing"):
        VisionBackbone(dim_model=32, weights=str(bad))


def test_backbone_imagenet_without_cache_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr(torch.hub, "get_dir", lambda: str(tmp_path))
    with pytest.raises(FileNotFoundError, match="place it at"):
        VisionBackbone(dim_model=32, weights="imagenet")


def test_tsa_switch_and_sharing():
    off = VisionBackbone(dim_model=32, use_tsa=False)
    assert off.tsa is None
    on = VisionBackbone(dim_model=32, use_tsa=True, tsa_temperature=2.0, tsa_kernel_size=5)
    assert on.tsa.temperature == 2.0 and on.tsa.conv.kernel_size == (5, 5)
    shared = TemperatureScaledSpatialAttention()
    cams = [VisionBackbone(dim_model=32, tsa=shared) for _ in range(2)]
    assert cams[0].tsa is cams[1].tsa
    # alpha = 0 at init: TSA on and off give the same tokens for the same trunk and projection.
    off.load_state_dict({k: v for k, v in on.state_dict().items() if not k.startswith("tsa.")})
    x = torch.randn(1, 3, 64, 64)
    on.eval(), off.eval()
    torch.testing.assert_close(on(x)[0], off(x)[0])


def test_backbone_gradients_reach_trunk_and_tsa():
    backbone = VisionBackbone(dim_model=32)
    with torch.no_grad():
        backbone.tsa.alpha.fill_(0.5)
    tokens, _ = backbone(torch.randn(2, 3, 64, 96))
    tokens.square().mean().backward()
    assert backbone.trunk.conv1.weight.grad.abs().sum() > 0
    assert backbone.tsa.conv.weight.grad.abs().sum() > 0
