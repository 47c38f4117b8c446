"""Instruction encoder (paper 003 §4.2.1): a transformers text model, frozen, with DoRA adapters from peft, projected to
`dim_model`. Modes for the ablation: dora (the paper), frozen, full fine-tune, none (the policy skips text).

Paper 003's code is not public; the choices made where its text is silent are marked "Choice:" below.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import torch
import transformers
from torch import Tensor, nn

from models.common.adapters import adapt, base_model, default_target_modules

TEXT_MODES = ("dora", "frozen", "full", "none")

# Files of which a local folder needs at least one for AutoTokenizer to build a tokenizer.
TOKENIZER_FILES = (
    "tokenizer.json",
    "tokenizer_config.json",
    "vocab.txt",
    "vocab.json",
    "spiece.model",
    "tokenizer.model",
    "sentencepiece.bpe.model",
)
EXPORT_CONFIG = "text_encoder.json"
ADAPTER_DIR = "adapter"
FULL_ENCODER_DIR = "encoder"
PROJECTION_FILE = "projection.safetensors"
# Distinct instruction batches a caching encoder remembers (an evaluation sees a handful: one per sub-task).
CACHE_SIZE = 256


def remembered_states(
    memory: dict[str, Tensor],
    texts: list[str],
    encode: Callable[[list[str]], tuple[Tensor, Tensor]],
    device: torch.device,
) -> tuple[Tensor, Tensor]:
    """A frozen encoder's states of `texts`, each string encoded once: `memory` keeps its real-token states (L_i, H);
    the strings not in it (or on another device) go through `encode` (U strings -> hidden (U, L, H), attention_mask
    (U, L)) together. Returns hidden (U, L, H) zero-padded at the end, attention_mask (U, L) long (1 = real): the batch
    a tokenizer with right padding would give. Real tokens do not depend on the padding: the attention mask keeps
    every real token from attending to pads."""
    missing = [t for t in texts if t not in memory or memory[t].device != device]
    if missing:
        hidden, attention_mask = encode(missing)
        for text, h, m in zip(missing, hidden, attention_mask, strict=True):
            memory[text] = h[m.bool()].detach()
    rows = [memory[t] for t in texts]
    length = max(r.shape[0] for r in rows)
    hidden = rows[0].new_zeros(len(rows), length, rows[0].shape[-1])
    attention_mask = torch.zeros(len(rows), length, dtype=torch.long, device=rows[0].device)
    for i, r in enumerate(rows):
        hidden[i, : r.shape[0]] = r
        attention_mask[i, : r.shape[0]] = 1
    return hidden, attention_mask


@dataclass
class TextEncoderConfig:
    """How to build a TextEncoder.

    name_or_path: a hub id (offline: must already be in the HF cache) or a local folder readable by AutoModel /
        AutoTokenizer. A full SigLIP / SigLIP2 / CLIP checkpoint is fine: its text tower is used.
    mode: one of TEXT_MODES. target_modules: peft target names; None = every Linear of the encoder except pooled-output
        heads (for SigLIP: q/k/v/out_proj, fc1, fc2 in every layer). max_length: token budget per instruction.
    tokenizer_name_or_path: where the tokenizer lives if not beside the weights (an exported folder); None = same.
    """

    name_or_path: str | None = None
    mode: str = "dora"
    lora_r: int = 8
    lora_alpha: int = 16
    lora_dropout: float = 0.0
    target_modules: list[str] | None = None
    max_length: int = 32
    tokenizer_name_or_path: str | None = None

    def __post_init__(self):
        if self.mode not in TEXT_MODES:
            raise ValueError(f"text encoder mode={self.mode!r} is unknown; allowed: {', '.join(TEXT_MODES)}")
        if self.lora_r < 1:
            raise ValueError(f"text encoder lora_r={self.lora_r} must be >= 1")
        if not 0.0 <= self.lora_dropout < 1.0:
            raise ValueError(f"text encoder lora_dropout={self.lora_dropout} must be in [0, 1)")
        if self.max_length < 2:
            raise ValueError(f"text encoder max_length={self.max_length} must be >= 2")


def load_tokenizer(path: str):
    """AutoTokenizer from a local folder or a cached hub id, with a pad token; clear errors otherwise."""
    local = Path(path)
    if local.is_dir() and not any((local / name).is_file() for name in TOKENIZER_FILES):
        raise ValueError(
            f"text encoder folder {str(local)!r} has no tokenizer (expected one of {', '.join(TOKENIZER_FILES)}); "
            "save one there with tokenizer.save_pretrained(folder), or set tokenizer_name_or_path"
        )
    try:
        tokenizer = transformers.AutoTokenizer.from_pretrained(path)
    except (OSError, ValueError, TypeError, KeyError) as err:
        raise ValueError(
            f"cannot load a tokenizer from {path!r} (a local folder with tokenizer files, or a hub id already in the "
            f"offline HF cache): {err}"
        ) from err
    if tokenizer.pad_token is None:
        if tokenizer.eos_token is None:
            raise ValueError(f"tokenizer at {path!r} has neither a pad nor an eos token; batches cannot be padded")
        tokenizer.pad_token = tokenizer.eos_token
    return tokenizer


def _load_text_model(path: str) -> nn.Module:
    """AutoModel for text-only checkpoints; the text tower (e.g. SiglipTextModel) for dual-encoder ones."""
    try:
        config = transformers.AutoConfig.from_pretrained(path)
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"cannot read a transformers config from text encoder name_or_path={path!r}: {err}") from err
    text_config = getattr(config, "text_config", None)
    target = text_config if text_config is not None else config
    if text_config is not None or type(config).__name__.endswith("TextConfig"):
        # SiglipTextConfig -> SiglipTextModel, Siglip2TextConfig -> Siglip2TextModel, CLIPTextConfig -> CLIPTextModel.
        # For a dual checkpoint AutoModel would build the whole model (whose forward needs pixels); a standalone
        # SigLIP text tower ("siglip_text_model") is not in AutoModel's table at all.
        name = type(target).__name__.removesuffix("Config") + "Model"
        cls = getattr(transformers, name, None)
        if cls is None:
            raise ValueError(f"{path!r} is a {config.model_type} checkpoint whose text tower class {name} is unknown")
        return cls.from_pretrained(path)
    try:
        return transformers.AutoModel.from_pretrained(path)
    except ValueError as err:
        if "Unrecognized configuration class" not in str(err):
            raise
        raise ValueError(
            f"text encoder name_or_path={path!r}: model_type {config.model_type!r} is not one AutoModel can build; "
            "allowed are text encoders with per-token hidden states (SigLIP/SigLIP2/CLIP text towers, BERT-like)"
        ) from None


class TextEncoder(nn.Module):
    """Tokenizer + text model (+ DoRA) + Linear(hidden_size -> dim_model).

    forward(texts: list[str] of length B) -> tokens (B, L, dim_model), pad_mask (B, L) bool, True = padding;
    L = longest tokenised instruction in the batch, <= cfg.max_length.

    Choices: per-token features from `last_hidden_state` (the fusion module attends over tokens; the paper does not say
    which output it uses); padding to the batch's longest string with an attention mask, not SigLIP's pad-to-64
    (pads are masked in the encoder and downstream, and it is cheaper); DoRA is peft's (the magnitude rescales the
    column-normalised W + BA, Liu et al. 2024), which paper 003 writes without the normalisation as ((W + AB) ⊙ M).
    In frozen mode the encoder stays in eval mode and runs without autograd.
    """

    def __init__(self, cfg: TextEncoderConfig, dim_model: int):
        super().__init__()
        if cfg.mode == "none":
            raise ValueError("text encoder mode='none' builds no TextEncoder: the policy should skip the text branch")
        if not cfg.name_or_path:
            raise ValueError(f"text encoder name_or_path is required for mode={cfg.mode!r} (a hub id or local folder)")
        self.cfg = cfg
        self.dim_model = dim_model
        self.tokenizer = load_tokenizer(cfg.tokenizer_name_or_path or cfg.name_or_path)
        model = _load_text_model(cfg.name_or_path)
        hidden_size = getattr(model.config, "hidden_size", None)
        if not isinstance(hidden_size, int):
            raise ValueError(
                f"text model at {cfg.name_or_path!r} ({type(model).__name__}) has no config.hidden_size; allowed are "
                "encoder models that return last_hidden_state (SigLIP/SigLIP2/CLIP text towers, BERT-like models)"
            )
        self.hidden_size = hidden_size
        model, self.target_modules = adapt(
            model,
            cfg.mode,
            lora_r=cfg.lora_r,
            lora_alpha=cfg.lora_alpha,
            lora_dropout=cfg.lora_dropout,
            target_modules=cfg.target_modules,
        )
        self.encoder = model
        self.proj = nn.Linear(hidden_size, dim_model)
        # None = off. `cache_outputs()` turns it on for a model whose weights no longer change.
        self._cache: dict[tuple[str, ...], tuple[Tensor, Tensor]] | None = None
        # Frozen mode: the encoder is a fixed function of the string, so its hidden states are remembered per string
        # for the whole run, training included (only the projection after it learns). On the CPU demo this is the
        # difference between ~120 and ~170 samples/s (scripts/bench_train.py).
        self._frozen_hidden: dict[str, Tensor] = {}

    @property
    def base_model(self) -> nn.Module:
        """The transformers model underneath the peft wrapper (the same object in frozen / full mode)."""
        return base_model(self.encoder)

    def adapter_parameters(self) -> list[nn.Parameter]:
        """Trainable encoder parameters: DoRA's A, B, magnitude (dora), all but unused heads (full), none (frozen)."""
        return [p for p in self.encoder.parameters() if p.requires_grad]

    def train(self, mode: bool = True):
        super().train(mode)
        if self.cfg.mode == "frozen":
            self.encoder.eval()  # no dropout in a frozen encoder: its features are a fixed function of the text
        if mode:
            self._cache = None  # weights about to change: cached features would go stale
        return self

    def cache_outputs(self, enabled: bool = True) -> None:
        """Remember the projected features of each distinct instruction batch seen in eval mode without autograd.

        For inference wrappers: a closed-loop controller sends the same instruction for hundreds of steps, and in
        the CPU-demo ACT the text encoder is a large part of a forward pass (`scripts/bench_inference.py --export`).
        Only valid while the weights stay as they are: `train()` turns the cache off again. Outputs equal the
        uncached ones exactly (the same batch of strings, so the same padding). enabled=False turns it off.
        """
        self._cache = {} if enabled else None

    def tokenize(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """texts: U strings -> input_ids (U, L) long, attention_mask (U, L) long (1 = real token)."""
        batch = self.tokenizer(
            texts, padding="longest", truncation=True, max_length=self.cfg.max_length, return_tensors="pt"
        )
        return batch["input_ids"], batch["attention_mask"]

    def encode_unique(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """texts: U distinct strings -> hidden (U, L, hidden_size), attention_mask (U, L) on the module's device."""
        if self.cfg.mode == "frozen":
            return self._encode_frozen(texts)
        return self._encode(texts)

    def _encode_frozen(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """encode_unique for a frozen encoder: each string's real-token hidden states are computed once and kept;
        a batch pads them (zeros, masked) to its longest (`remembered_states`)."""
        return remembered_states(self._frozen_hidden, texts, self._encode, self.proj.weight.device)

    def _encode(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        device = self.proj.weight.device
        input_ids, attention_mask = self.tokenize(texts)
        input_ids, attention_mask = input_ids.to(device), attention_mask.to(device)
        with torch.set_grad_enabled(torch.is_grad_enabled() and self.cfg.mode != "frozen"):
            out = self.encoder(input_ids=input_ids, attention_mask=attention_mask)
        hidden = getattr(out, "last_hidden_state", None)
        if hidden is None:
            raise ValueError(
                f"text model at {self.cfg.name_or_path!r} returned no last_hidden_state (got {type(out).__name__}); "
                "allowed are encoder models with per-token hidden states"
            )
        return hidden, attention_mask

    def forward(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """texts: B strings -> tokens (B, L, dim_model), pad_mask (B, L) bool, True = padding."""
        if isinstance(texts, str) or len(texts) == 0:
            raise ValueError(f"TextEncoder expects a non-empty list of strings, got {texts!r}")
        # Instructions repeat a lot within a batch: run the encoder once per distinct string, then index back.
        unique = list(dict.fromkeys(texts))
        row = {text: i for i, text in enumerate(unique)}
        tokens, attention_mask = self._encode_and_project(unique)
        index = torch.tensor([row[t] for t in texts], device=tokens.device)
        return tokens.index_select(0, index), attention_mask.index_select(0, index) == 0

    def _encode_and_project(self, unique: list[str]) -> tuple[Tensor, Tensor]:
        """unique: U distinct strings -> projected tokens (U, L, dim_model), attention_mask (U, L); cached if on."""
        use_cache = self._cache is not None and not self.training and not torch.is_grad_enabled()
        key = tuple(unique)
        if use_cache and key in self._cache:
            return self._cache[key]
        hidden, attention_mask = self.encode_unique(unique)
        out = self.proj(hidden), attention_mask  # project the U unique rows, not the B repeated ones
        if use_cache:
            if len(self._cache) >= CACHE_SIZE:
                self._cache.clear()
            self._cache[key] = out
        return out

    # ---- export: plain files only (json, safetensors, tokenizer files), no pickles ----

    def save_adapter(self, folder: str | Path) -> Path:
        """Write what rebuilds this encoder with `TextEncoder.from_adapter(folder)`; returns the folder.

        folder/ tokenizer files, text_encoder.json (settings + dim_model), projection.safetensors, and
          adapter/ (dora: peft adapter_config.json + adapter_model.safetensors) or encoder/ (full: the tuned model).
        Frozen and dora modes need the base weights (cfg.name_or_path) again at load time; full mode does not.
        """
        from safetensors.torch import save_file

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        self.tokenizer.save_pretrained(folder)
        settings = dataclasses.asdict(self.cfg)
        settings["target_modules"] = self.target_modules or settings["target_modules"]
        settings["tokenizer_name_or_path"] = None
        meta = {"config": settings, "dim_model": self.dim_model, "hidden_size": self.hidden_size}
        (folder / EXPORT_CONFIG).write_text(json.dumps(meta, indent=2))
        if self.cfg.mode == "dora":
            self.encoder.save_pretrained(folder / ADAPTER_DIR)
        elif self.cfg.mode == "full":
            self.base_model.save_pretrained(folder / FULL_ENCODER_DIR)
        save_file(
            {k: v.detach().contiguous().cpu() for k, v in self.proj.state_dict().items()}, folder / PROJECTION_FILE
        )
        return folder

    @classmethod
    def from_adapter(cls, folder: str | Path, name_or_path: str | None = None) -> TextEncoder:
        """Rebuild from `save_adapter(folder)`. name_or_path overrides where the base weights are (dora / frozen)."""
        from safetensors.torch import load_file

        folder = Path(folder)
        meta_file = folder / EXPORT_CONFIG
        if not meta_file.is_file():
            raise ValueError(f"{str(folder)!r} is not a saved text encoder: {EXPORT_CONFIG} is missing")
        meta = json.loads(meta_file.read_text())
        settings = dict(meta["config"], tokenizer_name_or_path=str(folder))
        if settings["mode"] == "full":
            settings["name_or_path"] = str(folder / FULL_ENCODER_DIR)
        elif name_or_path is not None:
            settings["name_or_path"] = name_or_path
        encoder = cls(TextEncoderConfig(**settings), dim_model=meta["dim_model"])
        if settings["mode"] == "dora":
            from peft import set_peft_model_state_dict

            state = load_file(str(folder / ADAPTER_DIR / "adapter_model.safetensors"))
            result = set_peft_model_state_dict(encoder.encoder, state)
            missing = [k for k in result.missing_keys if "lora_" in k]
            if missing or result.unexpected_keys:
                raise ValueError(
                    f"{folder / ADAPTER_DIR}: adapter does not fit {settings['name_or_path']!r}: "
                    f"missing {missing[:5]}, unexpected {list(result.unexpected_keys)[:5]}"
                )
        encoder.proj.load_state_dict(load_file(str(folder / PROJECTION_FILE)))
        return encoder


def cache_text_outputs(model: nn.Module, enabled: bool = True) -> int:
    """`TextEncoder.cache_outputs(enabled)` in every text encoder of model (on: its weights are fixed from now on);
    returns how many. A model without text (or π's, whose instruction runs through the LM with the images) has none."""
    encoders = [m for m in model.modules() if isinstance(m, TextEncoder)]
    for encoder in encoders:
        encoder.cache_outputs(enabled)
    return len(encoders)


__all__ = [
    "TEXT_MODES",
    "TextEncoder",
    "TextEncoderConfig",
    "cache_text_outputs",
    "remembered_states",
    "default_target_modules",
    "load_tokenizer",
]
