"""Bidirectional cross-attention: shapes, padding isolation, parallel branches, gradients."""

import pytest
import torch

from models.common.fusion import BidirectionalCrossAttention

B, NV, NT, D = 3, 12, 5, 32


def _inputs(seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    visual = torch.randn(B, NV, D, generator=g)
    text = torch.randn(B, NT, D, generator=g)
    pad = torch.zeros(B, NT, dtype=torch.bool)
    pad[0, 3:] = True  # row 0: 3 real tokens
    pad[2, 1:] = True  # row 2: 1 real token
    return visual, text, pad


def _bca(**kw) -> BidirectionalCrossAttention:
    torch.manual_seed(0)
    return BidirectionalCrossAttention(D, n_heads=4, **kw).eval()


@pytest.mark.parametrize("ffn", [None, 0])
def test_shapes(ffn):
    visual, text, pad = _inputs()
    v, t = _bca(dim_feedforward=ffn)(visual, text, pad)
    assert v.shape == (B, NV, D) and t.shape == (B, NT, D)
    v, t = _bca()(visual, text, None)
    assert v.shape == (B, NV, D) and t.shape == (B, NT, D)


def test_padded_text_does_not_change_visual():
    bca = _bca()
    visual, text, pad = _inputs()
    v1, t1 = bca(visual, text, pad)
    text2 = text.clone()
    text2[pad] = torch.randn(int(pad.sum()), D) * 100 + 7  # wild values at padded positions only
    v2, t2 = bca(visual, text2, pad)
    torch.testing.assert_close(v1, v2, rtol=0, atol=1e-6)
    torch.testing.assert_close(t1[~pad], t2[~pad], rtol=0, atol=1e-6)  # real text tokens do not see other tokens
    # Without the mask the same change does reach the visual tokens: the mask is what isolates them.
    assert not torch.allclose(bca(visual, text, None)[0], bca(visual, text2, None)[0])


def test_branches_are_parallel():
    """Each branch reads the other's input: visual' depends on text only through visual_to_text, and vice versa."""
    bca = _bca()
    visual, text, pad = _inputs()
    v, t = bca(visual, text, pad)
    torch.testing.assert_close(v, bca.visual_to_text(visual, text, pad, None, None))
    torch.testing.assert_close(t, bca.text_to_visual(text, visual, None, None, None))


def test_all_padding_row_passes_through_finite():
    bca = _bca(dim_feedforward=0)
    visual, text, pad = _inputs()
    pad[1] = True
    v, t = bca(visual, text, pad)
    assert torch.isfinite(v).all() and torch.isfinite(t).all()
    # No text to attend to: row 1 is only residual + LayerNorm of its own tokens.
    torch.testing.assert_close(v[1], bca.visual_to_text.norm(visual[1]))


def test_both_branches_get_gradients():
    bca = BidirectionalCrossAttention(D, n_heads=4).train()
    visual, text, pad = _inputs()
    visual.requires_grad_(True)
    text.requires_grad_(True)
    v, t = bca(visual, text, pad)
    (v.square().mean() + t[~pad].square().mean()).backward()
    for name, p in bca.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name
    assert visual.grad.abs().sum() > 0 and text.grad[~pad].abs().sum() > 0
    assert text.grad[pad].abs().sum() == 0  # padded tokens feed nothing real


def test_visual_positions_enter_queries_and_keys():
    bca = _bca()
    visual, text, pad = _inputs()
    pos = torch.randn(1, NV, D)
    assert not torch.allclose(bca(visual, text, pad)[0], bca(visual, text, pad, visual_pos=pos)[0])
    assert not torch.allclose(bca(visual, text, pad)[1], bca(visual, text, pad, visual_pos=pos)[1])


def test_bad_shapes():
    with pytest.raises(ValueError, match="divisible"):
        BidirectionalCrossAttention(30, n_heads=4)
    visual, text, pad = _inputs()
    with pytest.raises(ValueError, match="text_pad_mask"):
        _bca()(visual, text, pad[:, :2])
