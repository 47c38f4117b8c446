"""TextEncoder on tiny offline SigLIP / BERT folders: DoRA trains only adapters; modes, dedupe, padding, export."""

from pathlib import Path

import pytest
import torch
from transformers import SiglipModel, SiglipTextModel

from models.common.text import TextEncoder, TextEncoderConfig

TEXTS = ["pick the red cube", "open", "pick the red cube", "place the cube on the balance", "open"]


def _encoder(folder, mode="dora", dim_model=16, **kw) -> TextEncoder:
    torch.manual_seed(0)
    return TextEncoder(TextEncoderConfig(name_or_path=folder, mode=mode, **kw), dim_model=dim_model)


def _steps(te: TextEncoder, n: int = 3) -> None:
    opt = torch.optim.AdamW([p for p in te.parameters() if p.requires_grad], lr=1e-2)
    for _ in range(n):
        tokens, pad = te(TEXTS)
        loss = tokens.masked_fill(pad[..., None], 0).square().mean() + tokens.sum() * 1e-3
        opt.zero_grad()
        loss.backward()
        opt.step()


@pytest.mark.parametrize("folder_fixture", ["siglip_folder", "bert_folder"])
def test_dora_trains_only_adapters(folder_fixture, request):
    te = _encoder(request.getfixturevalue(folder_fixture))
    trainable = {n for n, p in te.named_parameters() if p.requires_grad}
    assert trainable, "nothing to train"
    assert all("lora_" in n or n.startswith("proj.") for n in trainable), sorted(trainable)
    assert any("lora_magnitude_vector" in n for n in trainable)  # DoRA, not plain LoRA
    base_before = {n: p.detach().clone() for n, p in te.named_parameters() if not p.requires_grad}
    adapter_before = {n: p.detach().clone() for n, p in te.named_parameters() if "lora_" in n}
    te.train()
    _steps(te)
    after = dict(te.named_parameters())
    for n, p in base_before.items():
        assert torch.equal(after[n], p), f"base weight {n} changed"
    unchanged = [n for n, p in adapter_before.items() if torch.equal(after[n], p)]
    assert not unchanged, f"adapter weights did not train: {unchanged}"


def test_dora_targets_attention_and_mlp_not_heads(siglip_folder, bert_folder):
    te = _encoder(siglip_folder)
    leaves = sorted({n.rsplit(".", 1)[-1] for n in te.target_modules})
    assert leaves == ["fc1", "fc2", "k_proj", "out_proj", "q_proj", "v_proj"]
    assert len(te.target_modules) == 2 * 6
    bert = _encoder(bert_folder)
    assert not any("pooler" in n for n in bert.target_modules) and len(bert.target_modules) == 2 * 6


def test_dora_reload_through_from_pretrained(siglip_folder, tmp_path):
    """save_pretrained -> from_pretrained of the base keeps the weights; the adapter round-trips through files."""
    te = _encoder(siglip_folder)
    _steps(te, 2)
    te.eval()
    out, pad = te(TEXTS)
    export = te.save_adapter(tmp_path / "text")
    files = {p.name for p in Path(export).rglob("*") if p.is_file()}
    assert not {f for f in files if f.endswith((".bin", ".pt", ".pth", ".pkl", ".pickle"))}, files
    assert {"adapter_model.safetensors", "adapter_config.json", "projection.safetensors", "text_encoder.json"} <= files
    again = TextEncoder.from_adapter(export).eval()
    out2, pad2 = again(TEXTS)
    assert torch.equal(pad, pad2)
    torch.testing.assert_close(out, out2)
    base = SiglipTextModel.from_pretrained(siglip_folder)
    torch.testing.assert_close(
        again.base_model.embeddings.token_embedding.weight, base.embeddings.token_embedding.weight, rtol=0, atol=0
    )


def test_full_mode_round_trip_needs_no_base(siglip_folder, tmp_path):
    te = _encoder(siglip_folder, mode="full")
    _steps(te, 1)
    te.eval()
    export = te.save_adapter(tmp_path / "full")
    again = TextEncoder.from_adapter(export).eval()
    torch.testing.assert_close(te(TEXTS)[0], again(TEXTS)[0])


def test_frozen_mode_has_no_encoder_grads(siglip_folder):
    te = _encoder(siglip_folder, mode="frozen")
    assert not any(p.requires_grad for p in te.encoder.parameters())
    te.train()
    assert not te.encoder.training and te.proj.training  # no dropout in a frozen encoder
    tokens, _ = te(TEXTS)
    tokens.sum().backward()
    assert all(p.grad is None for p in te.encoder.parameters())
    assert te.proj.weight.grad is not None
    assert te.adapter_parameters() == []


def test_full_mode_all_grads(siglip_folder):
    te = _encoder(siglip_folder, mode="full")
    tokens, pad = te(TEXTS)
    tokens.masked_fill(pad[..., None], 0).square().sum().backward()
    no_grad = [n for n, p in te.named_parameters() if p.requires_grad and (p.grad is None or p.grad.abs().sum() == 0)]
    assert not no_grad, no_grad
    # The pooled-output head is unused (we read per-token states): frozen so DDP sees no unused trainable parameter.
    frozen = [n for n, p in te.encoder.named_parameters() if not p.requires_grad]
    assert frozen == ["head.weight", "head.bias"]


def test_dedupe_runs_encoder_on_unique_strings(siglip_folder):
    te = _encoder(siglip_folder).eval()
    seen = []
    te.base_model.register_forward_pre_hook(lambda m, a, kw: seen.append(kw["input_ids"].shape[0]), with_kwargs=True)
    tokens, pad = te(TEXTS)
    assert seen == [3]  # 5 strings, 3 distinct
    assert tokens.shape[0] == 5
    assert torch.equal(tokens[0], tokens[2]) and torch.equal(tokens[1], tokens[4]) and torch.equal(pad[0], pad[2])


def test_cached_outputs_equal_fresh_ones_and_skip_the_encoder_until_training_resumes(siglip_folder):
    te = _encoder(siglip_folder)
    _steps(te, 1)  # adapters away from their init, so a stale cache would show
    te.eval()
    runs = []
    te.base_model.register_forward_pre_hook(lambda m, a, kw: runs.append(kw["input_ids"].shape[0]), with_kwargs=True)
    with torch.no_grad():
        fresh, fresh_pad = te(TEXTS)
        te.cache_outputs()
        first, _ = te(TEXTS)
        again, again_pad = te(TEXTS)
        assert runs == [3, 3]  # the cached call ran no encoder
        assert torch.equal(again, fresh) and torch.equal(again_pad, fresh_pad) and torch.equal(first, fresh)
        te(["open"])  # another batch of instructions is encoded (and remembered) on its own
        te(["open"])
        assert runs == [3, 3, 1]
    te(TEXTS)  # with autograd on, features are computed afresh (they may be trained through)
    assert runs == [3, 3, 1, 3]
    te.train()
    _steps(te, 1)
    te.eval()
    with torch.no_grad():
        moved, _ = te(TEXTS)
    assert runs[-1] == 3 and not torch.equal(moved, fresh)  # training turned the cache off: nothing stale


def test_pad_mask_and_padding_invariance(siglip_folder):
    te = _encoder(siglip_folder).eval()
    tokens, pad = te(["pick the red cube", "open"])
    assert tokens.shape == (2, 4, 16) and pad.dtype == torch.bool
    assert pad.tolist() == [[False] * 4, [False, True, True, True]]
    alone, alone_pad = te(["open"])
    assert alone.shape == (1, 1, 16) and not alone_pad.any()
    # The attention mask reaches the encoder: padding does not change the real token's features.
    torch.testing.assert_close(tokens[1, :1], alone[0], atol=1e-5, rtol=1e-5)


def test_max_length_truncates(siglip_folder):
    te = _encoder(siglip_folder, max_length=3)
    tokens, pad = te(["place the cube on the balance"])
    assert tokens.shape[1] == 3 and not pad.any()


def test_full_siglip_checkpoint_uses_text_tower(siglip_full_folder):
    te = _encoder(siglip_full_folder, mode="frozen")
    assert isinstance(te.base_model, SiglipTextModel)
    full = SiglipModel.from_pretrained(siglip_full_folder)
    torch.testing.assert_close(
        te.base_model.embeddings.token_embedding.weight,
        full.text_model.embeddings.token_embedding.weight,
        rtol=0,
        atol=0,
    )
    assert te(["open the drawer"])[0].shape == (1, 3, 16)


def test_folder_without_tokenizer_is_a_clear_error(tmp_path, siglip_folder):
    folder = tmp_path / "weights_only"
    SiglipTextModel.from_pretrained(siglip_folder).save_pretrained(folder)
    with pytest.raises(ValueError, match=r"weights_only.*no tokenizer"):
        _encoder(str(folder))


def test_tokenizer_can_live_elsewhere(tmp_path, siglip_folder, save_tokenizer):
    folder, tok = tmp_path / "weights_only", tmp_path / "tok"
    SiglipTextModel.from_pretrained(siglip_folder).save_pretrained(folder)
    save_tokenizer(tok)
    te = _encoder(str(folder), tokenizer_name_or_path=str(tok))
    assert te(["open"])[0].shape == (1, 1, 16)


def test_bad_settings():
    with pytest.raises(ValueError, match=r"mode='lora'.*dora, frozen, full, none"):
        TextEncoderConfig(name_or_path="x", mode="lora")
    with pytest.raises(ValueError, match="mode='none'"):
        TextEncoder(TextEncoderConfig(name_or_path="x", mode="none"), dim_model=8)
    with pytest.raises(ValueError, match="name_or_path is required"):
        TextEncoder(TextEncoderConfig(), dim_model=8)


def test_empty_batch_and_model_without_hidden_states(siglip_folder):
    te = _encoder(siglip_folder, mode="frozen")
    with pytest.raises(ValueError, match="non-empty list"):
        te([])

    class NoHidden(torch.nn.Module):
        def forward(self, input_ids, attention_mask):
            return {"logits": input_ids.float()}

    te.encoder = NoHidden()
    with pytest.raises(ValueError, match="no last_hidden_state"):
        te(["open"])
