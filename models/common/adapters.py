"""How a pretrained transformers model is trained inside a policy: DoRA adapters (peft), frozen, or fully tuned.

Shared by the ACT text encoder and the π-style policy's vision tower and language model, so "dora" means the same
thing everywhere: every base weight frozen, `lora_A`, `lora_B` and `lora_magnitude_vector` trained.
"""

from __future__ import annotations

from torch import nn

ADAPTER_MODES = ("dora", "frozen", "full")

# Module-path components of layers that produce a pooled / projected output we do not use (we read per-token
# hidden states). They get neither adapters nor gradients: unused trainable parameters break DDP.
UNUSED_OUTPUT_MODULES = frozenset({"pooler", "head", "heads", "lm_head", "classifier", "text_projection"})


def is_unused_output(name: str) -> bool:
    """True for a parameter / module path inside a pooled-output head (see UNUSED_OUTPUT_MODULES)."""
    return any(part in UNUSED_OUTPUT_MODULES for part in name.split("."))


def default_target_modules(model: nn.Module) -> list[str]:
    """Full names of every nn.Linear in `model` except pooled-output heads: the attention and MLP projections.

    Choice: the papers say adapters go "into the linear layers"; full names (not suffixes such as "dense") so that
    BERT's pooler.dense or SigLIP's pooling head is not caught.
    """
    names = [n for n, m in model.named_modules() if isinstance(m, nn.Linear) and not is_unused_output(n)]
    if not names:
        raise ValueError(f"found no nn.Linear layers for DoRA in {type(model).__name__}; set target_modules")
    return names


def adapt(
    model: nn.Module,
    mode: str,
    *,
    lora_r: int = 8,
    lora_alpha: int = 16,
    lora_dropout: float = 0.0,
    target_modules: list[str] | None = None,
) -> tuple[nn.Module, list[str]]:
    """(model prepared for `mode`, the DoRA target module names or []).

    dora: peft's `get_peft_model` with `LoraConfig(use_dora=True)`, which freezes every base weight;
    frozen: no gradients and eval mode (the caller keeps it there); full: everything trains but pooled-output heads.
    """
    if mode not in ADAPTER_MODES:
        raise ValueError(f"mode={mode!r} is unknown; allowed: {', '.join(ADAPTER_MODES)}")
    if mode == "dora":
        from peft import LoraConfig, get_peft_model

        targets = list(target_modules) if target_modules else default_target_modules(model)
        lora = LoraConfig(
            r=lora_r,
            lora_alpha=lora_alpha,
            lora_dropout=lora_dropout,
            target_modules=targets,
            use_dora=True,
            bias="none",
        )
        return get_peft_model(model, lora), targets
    if mode == "frozen":
        model.requires_grad_(False)
        model.eval()
        return model, []
    for name, p in model.named_parameters():
        p.requires_grad_(not is_unused_output(name))
    return model, []


def merge_adapters(model: nn.Module) -> int:
    """Fold every peft LoRA / DoRA layer inside `model` into its base weight; returns how many layers were merged.

    For a model that is only run from here on (an export in an inference wrapper): the function stays the same
    (eval mode: no adapter dropout), but peft no longer rebuilds each adapted weight and its norm on every call,
    which in the CPU-demo ACT's MiniLM encoder cost more than the encoder's own matmuls. Merging is not undone:
    unmerging subtracts in floating point, so a model that will train again must not be merged.
    """
    from peft.tuners.lora import LoraLayer

    merged = 0
    for module in model.modules():
        if isinstance(module, LoraLayer) and not module.merged:
            module.merge(safe_merge=True)  # safe: a NaN in the merged weight raises instead of being kept
            merged += 1
    return merged


def base_model(model: nn.Module) -> nn.Module:
    """The transformers model underneath a peft wrapper (the same object when not wrapped)."""
    return model.get_base_model() if hasattr(model, "get_base_model") else model


__all__ = ["ADAPTER_MODES", "adapt", "base_model", "default_target_modules", "is_unused_output", "merge_adapters"]
