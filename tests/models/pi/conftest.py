"""π-style policy test fixtures: tiny offline backbones, a test-size PiConfig (episodes: ../conftest.py)."""

from __future__ import annotations

import pytest
import torch

from models.tiny import TINY_BERT, TINY_LLAMA, TINY_SIGLIP_VISION, tiny_policy

TASKS = ["pick the red cube", "push the blue block", "open the box"]
VOCAB = sorted({w for t in TASKS for w in t.split()} | {"place", "green", "ball", "on", "a"})

# The tiny SigLIP vision tower (models/tiny.py): 32 x 32 input, 8-pixel patches -> 16 tokens per camera.
VISION_SIZES = TINY_SIGLIP_VISION
IMAGE_TOKENS = (VISION_SIZES["image_size"] // VISION_SIZES["patch_size"]) ** 2


def _save_tokenizer(folder) -> int:
    """A whitespace WordLevel tokenizer (pad id 0) saved into folder; returns its vocabulary size."""
    from tokenizers import Tokenizer, models, pre_tokenizers
    from transformers import PreTrainedTokenizerFast

    vocab = {"[PAD]": 0, "[UNK]": 1, **{w: i + 2 for i, w in enumerate(VOCAB)}}
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    PreTrainedTokenizerFast(tokenizer_object=tok, pad_token="[PAD]", unk_token="[UNK]").save_pretrained(folder)
    return len(vocab)


def _save_llama(folder, tokenizer: bool = True, max_position_embeddings: int = 128) -> str:
    """A random 2-layer LlamaModel (causal) saved with save_pretrained, with the tokenizer beside it or not."""
    from transformers import LlamaConfig, LlamaModel

    vocab_size = _save_tokenizer(folder) if tokenizer else len(VOCAB) + 2
    torch.manual_seed(0)
    sizes = {**TINY_LLAMA, "max_position_embeddings": max_position_embeddings}
    config = LlamaConfig(vocab_size=vocab_size, pad_token_id=0, **sizes)
    LlamaModel(config).save_pretrained(folder)
    return str(folder)


@pytest.fixture(scope="session")
def tiny_vision_path(tmp_path_factory) -> str:
    from models.pi.tiny import save_tiny_vision_tower

    return str(save_tiny_vision_tower(tmp_path_factory.mktemp("tiny_siglip_vision"), **VISION_SIZES))


@pytest.fixture(scope="session")
def tiny_llama_path(tmp_path_factory) -> str:
    return _save_llama(tmp_path_factory.mktemp("tiny_llama"))


@pytest.fixture(scope="session")
def llama_without_tokenizer_path(tmp_path_factory) -> str:
    return _save_llama(tmp_path_factory.mktemp("tiny_llama_no_tokenizer"), tokenizer=False)


@pytest.fixture(scope="session")
def short_context_llama_path(tmp_path_factory) -> str:
    """A Llama whose context (20 positions) is shorter than 16 image tokens + 1 state + 16 text tokens."""
    return _save_llama(tmp_path_factory.mktemp("tiny_llama_ctx20"), max_position_embeddings=20)


@pytest.fixture(scope="session")
def tiny_bert_path(tmp_path_factory) -> str:
    """A random 2-layer BertModel (bidirectional) + the same tokenizer."""
    from transformers import BertConfig, BertModel

    folder = tmp_path_factory.mktemp("tiny_bert")
    vocab_size = _save_tokenizer(folder)
    torch.manual_seed(0)
    config = BertConfig(vocab_size=vocab_size, pad_token_id=0, **TINY_BERT)
    BertModel(config).save_pretrained(folder)
    return str(folder)


@pytest.fixture
def make_config(tiny_vision_path, tiny_llama_path):
    """make_config(**overrides) -> PiConfig at the tiny size (models/tiny.py: k = 8, expert dim 32, 4 Euler steps),
    1 camera, executing whole chunks.

    A dict override of vision / language / expert / flow / mask is merged into the test-size dict, not replacing it.
    """
    from models.pi import PiConfig

    def make(**overrides):
        base = tiny_policy("pi")
        base.update(
            cameras=["top"],
            state_dim=4,
            action_dim=3,
            image_size=[64, 64],
            n_action_steps=base["chunk_size"],
            max_state_dim=8,
            max_action_dim=8,
            vision=dict(name_or_path=tiny_vision_path, mode="full"),
            language=dict(name_or_path=tiny_llama_path, mode="dora", **base["language"]),
            mask=dict(lambda_start=1.0, lambda_end=0.5, decay_steps=200),
        )
        for key, value in overrides.items():
            if isinstance(value, dict) and isinstance(base.get(key), dict):
                base[key] = {**base[key], **value}
            else:
                base[key] = value
        return PiConfig(**base)

    return make


@pytest.fixture
def make_policy_for(episodes):
    """make_policy_for(config, seed=0) -> PiPolicy built under torch.manual_seed(seed) with the episodes' stats."""
    from models.pi import PiPolicy

    def make(config, seed: int = 0):
        torch.manual_seed(seed)
        return PiPolicy(config, episodes.stats())

    return make


def train(policy, batch_fn, steps: int, lr: float = 3e-3) -> list[dict]:
    """AdamW (no weight decay, one rate for both groups) on `policy` for `steps` steps; batch_fn(step) -> batch."""
    groups = policy.parameter_groups()
    opt = torch.optim.AdamW([{"params": groups["backbone"]}, {"params": groups["other"]}], lr=lr, weight_decay=0.0)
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


@pytest.fixture
def helpers():
    """train as a namespace (conftest functions cannot be imported under --import-mode=importlib)."""
    return type("Helpers", (), {"train": staticmethod(train)})
