"""Shared fixtures for the ACT tests: tiny configs, an offline tiny SigLIP text model, synthetic episodes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from data.keys import ACTION, OBS_STATE, TASK, image_key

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
    cfg = SiglipTextConfig(
        vocab_size=100,
        hidden_size=32,
        num_hidden_layers=1,
        num_attention_heads=2,
        intermediate_size=64,
        max_position_embeddings=32,
        pad_token_id=0,
        bos_token_id=0,
        eos_token_id=0,
    )
    SiglipTextModel(cfg).save_pretrained(folder)
    fast.save_pretrained(folder)
    return str(folder)


@pytest.fixture(scope="session")
def tiny_text_path(tmp_path_factory) -> str:
    return _save_tiny_text_model(tmp_path_factory.mktemp("tiny_siglip_text"))


@pytest.fixture
def make_config(tiny_text_path):
    """make_config(text=False | True | "<mode>", **overrides) -> ActConfig at test size (dim 32, 1+1 layers, k=8).

    text=True means the paper's setting: the tiny SigLIP text model with DoRA, fused by BCA.
    """
    from models.act import ActConfig

    def make(text: bool | str = False, **overrides):
        base = dict(
            cameras=["top"],
            state_dim=4,
            action_dim=3,
            image_size=(64, 64),
            chunk_size=8,
            n_action_steps=8,
            dim_model=32,
            n_heads=2,
            dim_feedforward=64,
            n_encoder_layers=1,
            n_decoder_layers=1,
            n_vae_encoder_layers=1,
            dropout=0.0,
            latent_dim=8,
            kl_weight=1.0,
            use_bca=bool(text),
            mask=dict(lambda_start=1.0, lambda_end=0.5, decay_steps=200, schedule="cosine"),
        )
        if text:
            mode = text if isinstance(text, str) else "dora"
            base["text"] = dict(name_or_path=tiny_text_path, mode=mode, lora_r=4, lora_alpha=8, max_length=16)
        base.update(overrides)
        return ActConfig(**base)

    return make


class SyntheticEpisodes:
    """E episodes of length T with a smooth per-episode action trajectory.

    Frame t of episode e: the state holds the current action and the progress t/T; the image shows the episode's
    colour and a bar whose width grows with t (both plus noise). The action chunk is a_e(t .. t+k-1), zero-padded
    and flagged `action_is_pad` past the episode end, so the number of valid steps is min(k, T - t).
    """

    def __init__(self, n_episodes: int = 3, length: int = 12, chunk: int = 8, size: int = 64, cameras=("top",)):
        self.E, self.T, self.k, self.size, self.cameras = n_episodes, length, chunk, size, list(cameras)
        t = np.arange(length)[None, :, None] / length
        e = np.arange(n_episodes)[:, None, None]
        # (E, T, 3): a different phase / slope per episode.
        self.actions = np.concatenate(
            [np.sin(2 * np.pi * t + e), np.cos(np.pi * t * (1 + e)), 2 * t - 1 + 0.3 * e], axis=2
        ).astype(np.float32)
        self.colours = np.array([[220, 40, 40], [40, 40, 220], [40, 200, 40]], dtype=np.float32)[:n_episodes]

    def stats(self) -> dict:
        flat = self.actions.reshape(-1, 3)
        state = np.concatenate([flat, np.linspace(0, 1, len(flat))[:, None]], 1)
        return {
            OBS_STATE: {"mean": state.mean(0).tolist(), "std": state.std(0).tolist()},
            ACTION: {"mean": flat.mean(0).tolist(), "std": flat.std(0).tolist()},
        }

    def batch(self, frames: list[tuple[int, int]], seed: int, noise: float = 0.02) -> dict:
        """frames: (episode, t) pairs -> a policy batch."""
        rng = np.random.default_rng(seed)
        b, k, s = len(frames), self.k, self.size
        images = np.zeros((b, 3, s, s), np.float32)
        state = np.zeros((b, 4), np.float32)
        action = np.zeros((b, k, 3), np.float32)
        is_pad = np.ones((b, k), bool)
        for j, (e, t) in enumerate(frames):
            images[j] = self.colours[e][:, None, None] * 0.5
            width = int(round(s * (t + 1) / self.T))
            images[j, :, : s // 4, :width] = 255.0  # progress bar along the top
            state[j, :3] = self.actions[e, t]
            state[j, 3] = t / self.T
            n_valid = min(k, self.T - t)
            action[j, :n_valid] = self.actions[e, t : t + n_valid]
            is_pad[j, :n_valid] = False
        images = np.clip(images + rng.normal(0, 255 * noise, images.shape), 0, 255).astype(np.uint8)
        state = state + rng.normal(0, noise, state.shape).astype(np.float32)
        out = {image_key(cam): torch.from_numpy(images.copy()) for cam in self.cameras}
        out.update(
            {
                OBS_STATE: torch.from_numpy(state),
                ACTION: torch.from_numpy(action),
                "action_is_pad": torch.from_numpy(is_pad),
                TASK: [TASKS[e] for e, _ in frames],
            }
        )
        return out


@pytest.fixture
def episodes() -> SyntheticEpisodes:
    return SyntheticEpisodes()


@pytest.fixture
def make_episodes():
    """make_episodes(**kw) -> SyntheticEpisodes(**kw) (conftest cannot be imported under --import-mode=importlib)."""
    return SyntheticEpisodes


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
