"""ACT test fixtures: tiny configs, an offline tiny SigLIP text model (episodes: ../conftest.py)."""

from __future__ import annotations

import pytest
import torch

from models.tiny import TINY_SIGLIP_TEXT, tiny_policy

TASKS = ["pick the red cube", "push the blue block", "open the box"]
VOCAB = sorted({w for t in TASKS for w in t.split()} | {"place", "green", "ball"})


def _save_tiny_text_model(folder) -> str:
    """A random 1-layer SigLIP text model + a WordLevel tokenizer, saved so `from_pretrained(folder)` works offline."""
    from tokenizers import Tokenizer, models, pre_tokenizers
    from transformers import PreTrainedTokenizerFast, SiglipTextConfig, SiglipTextModel

    vocab = {"[PAD]": 0, "[UNK]": 1, **{w: i + 2 for i, w in enumerate(VOCAB)}}
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, pad_token="[PAD]", unk_token="[UNK]", eos_token="[PAD]")
    torch.manual_seed(0)
    # One layer and 32 positions, a size below the table's: the bounds of test_training_act were measured with it.
    sizes = {**TINY_SIGLIP_TEXT, "num_hidden_layers": 1, "max_position_embeddings": 32}
    cfg = SiglipTextConfig(vocab_size=100, pad_token_id=0, bos_token_id=0, eos_token_id=0, **sizes)
    SiglipTextModel(cfg).save_pretrained(folder)
    fast.save_pretrained(folder)
    return str(folder)


@pytest.fixture(scope="session")
def tiny_text_path(tmp_path_factory) -> str:
    return _save_tiny_text_model(tmp_path_factory.mktemp("tiny_siglip_text"))


@pytest.fixture
def make_config(tiny_text_path):
    """make_config(text=False | True | "<mode>", **overrides) -> ActConfig at the tiny size (models/tiny.py: dim 32,
    1+1 layers, k=8), executing whole chunks.

    text=True means the paper's setting: the tiny SigLIP text model with DoRA, fused by BCA.
    """
    from models.act import ActConfig

    def make(text: bool | str = False, **overrides):
        base = dict(
            **tiny_policy("act"),
            cameras=["top"],
            state_dim=4,
            action_dim=3,
            image_size=(64, 64),
            dropout=0.0,
            kl_weight=1.0,
            use_bca=bool(text),
            mask=dict(lambda_start=1.0, lambda_end=0.5, decay_steps=200, schedule="cosine"),
        )
        base["n_action_steps"] = base["chunk_size"]
        if text:
            mode = text if isinstance(text, str) else "dora"
            base["text"] = dict(name_or_path=tiny_text_path, mode=mode, lora_r=4, lora_alpha=8, max_length=16)
        base.update(overrides)
        return ActConfig(**base)

    return make


def train(policy, batch_fn, steps: int, lr: float = 2e-3, backbone_lr: float = 1e-4) -> list[dict]:
    """AdamW on `policy` for `steps` steps; batch_fn(step) -> batch. Returns the per-step metrics.

    The ResNet trunk gets its own, lower rate (as in real training): at the head's rate a randomly initialised trunk
    with frozen BatchNorm collapses to a constant output within a few steps.
    """
    groups = policy.parameter_groups()
    opt = torch.optim.AdamW(
        [{"params": groups["backbone"], "lr": backbone_lr}, {"params": groups["other"], "lr": lr}], weight_decay=0.0
    )
    policy.train()
    history = []
    for step in range(steps):
        loss, metrics = policy(batch_fn(step), step)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 10.0)
        opt.step()
        history.append(metrics)
    return history


@torch.no_grad()
def evaluate(policy, batch) -> dict:
    """Eval-mode (z = 0, no dropout) loss metrics on `batch`."""
    policy.eval()
    _, metrics = policy(batch, 0)
    return metrics


@pytest.fixture
def helpers():
    """train / evaluate as a namespace (conftest functions cannot be imported under --import-mode=importlib)."""
    return type("Helpers", (), {"train": staticmethod(train), "evaluate": staticmethod(evaluate)})
