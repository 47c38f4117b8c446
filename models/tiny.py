"""One table of tiny sizes: the smallest policies, and random stand-ins for their pretrained parts, that still
exercise every part of the code (tests, benchmarks, `debug=true`).

Sizes only: plain dicts of config fields, nested like the configs, and nothing here imports a model, so every layer
can read the table. What a policy's shape is (cameras, state and action dims, image size; π's max dims, which must
hold the robot's) comes from the dataset or the test, not from here (`FROM_DATASET` leaves it for `stage=fit`).

    config = {**tiny_policy("act"), "cameras": ["top"], "state_dim": 4, "action_dim": 3, "image_size": [32, 32]}
    settings = with_tiny_sizes({"name": "pi", ...})   # a policy's settings shrunk key by key (`debug=true`)
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

# ---- policies (ActConfig / PiConfig fields) ---------------------------------------------------------------------

# A training step of either takes well under a second on 2 cores.
TINY_ACT: dict[str, Any] = {
    "dim_model": 32,
    "n_heads": 2,
    "dim_feedforward": 64,
    "n_encoder_layers": 1,
    "n_decoder_layers": 1,
    "n_vae_encoder_layers": 1,
    "chunk_size": 8,
    "n_action_steps": 4,
    "latent_dim": 8,
}
TINY_PI_EXPERT: dict[str, Any] = {"dim": 32, "n_layers": 1, "n_heads": 2, "dim_feedforward": 64}
TINY_PI: dict[str, Any] = {
    "chunk_size": 8,
    "n_action_steps": 4,
    "expert": TINY_PI_EXPERT,
    "flow": {"num_steps": 4},
    "language": {"max_length": 16, "lora_r": 4, "lora_alpha": 8},  # instruction tokens; the DoRA adapters' rank
}
TINY_POLICIES: dict[str, dict[str, Any]] = {"act": TINY_ACT, "pi": TINY_PI}

# Empty shape fields: `stage=fit` fills cameras, state/action dims and image size in from the dataset.
FROM_DATASET: dict[str, Any] = {"cameras": [], "state_dim": 0, "action_dim": 0, "image_size": []}

# ---- random stand-ins for pretrained transformers models (their `*Config` keyword arguments) ------------------

# SigLIP vision tower: 32 x 32 input, 8-pixel patches -> 16 tokens per camera.
TINY_SIGLIP_VISION: dict[str, Any] = {
    "image_size": 32,
    "patch_size": 8,
    "hidden_size": 32,
    "intermediate_size": 64,
    "num_hidden_layers": 1,
    "num_attention_heads": 2,
}
# The CPU demo's vision tower (configs/policy/pi.yaml's `${tiny_vision_tower:}`, models.pi.tiny.demo_vision_tower):
# 96 x 96 input (the env's 96 x 128 images fit with padding), 16-pixel patches = 36 tokens. Larger than the tests'
# stand-in because the demo trains a policy that has to work.
DEMO_SIGLIP_VISION: dict[str, Any] = {
    "image_size": 96,
    "patch_size": 16,
    "hidden_size": 128,
    "intermediate_size": 256,
    "num_hidden_layers": 2,
    "num_attention_heads": 4,
}
TINY_SIGLIP_TEXT: dict[str, Any] = {
    "hidden_size": 32,
    "num_hidden_layers": 2,
    "num_attention_heads": 2,
    "intermediate_size": 64,
    "max_position_embeddings": 64,
}
TINY_BERT: dict[str, Any] = dict(TINY_SIGLIP_TEXT)  # bidirectional, the same sizes
# Causal; 2 layers so that `language.hidden_layer` has a middle to choose; one key/value head (grouped queries).
TINY_LLAMA: dict[str, Any] = {
    "hidden_size": 32,
    "intermediate_size": 64,
    "num_hidden_layers": 2,
    "num_attention_heads": 2,
    "num_key_value_heads": 1,
    "max_position_embeddings": 128,
}


def tiny_policy(name: str) -> dict[str, Any]:
    """The tiny sizes of policy `name` ("act" or "pi") as config fields (nested dicts for nested configs), a copy."""
    if name not in TINY_POLICIES:
        raise ValueError(f"no tiny sizes for policy {name!r}; known: {sorted(TINY_POLICIES)}")
    return copy.deepcopy(TINY_POLICIES[name])


def with_tiny_sizes(settings: Mapping[str, Any]) -> dict[str, Any]:
    """A policy's settings ({"name": ..., config fields}) with its tiny sizes merged in, nested dicts key by key, so
    that what the sizes do not name (a text model, a vision backbone, the mask head's schedule) is kept."""
    return _merged(dict(settings), tiny_policy(str(settings.get("name"))))


def _merged(base: dict, change: Mapping[str, Any]) -> dict:
    out = dict(base)
    for key, value in change.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merged(dict(out[key]), value)
        else:
            out[key] = copy.deepcopy(value)
    return out


__all__ = [
    "DEMO_SIGLIP_VISION",
    "FROM_DATASET",
    "TINY_ACT",
    "TINY_BERT",
    "TINY_LLAMA",
    "TINY_PI",
    "TINY_PI_EXPERT",
    "TINY_POLICIES",
    "TINY_SIGLIP_TEXT",
    "TINY_SIGLIP_VISION",
    "tiny_policy",
    "with_tiny_sizes",
]
