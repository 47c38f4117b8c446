"""The vision-language prefix of the π-style policy: camera images, the projected state and the instruction tokens
run through a transformers language model, whose hidden states the action expert attends to.

    images (all cameras) ─ resize with padding ─ vision tower (SigLIP) ─ Linear → LM width ─ + camera embedding ┐
    state (zero-padded to max_state_dim) ─ Linear → LM width ──────────────────────────────────────────────────┤
    instruction ─ tokenizer ─ LM input embeddings ─────────────────────────────────────────────────────────────┘
        [images, state, text] ─ language model (inputs_embeds) ─ hidden_states[hidden_layer] → memory (B, P, H)

Choices where π0 / SmolVLA and the issue leave room:
- Two separate transformers models (a vision tower and a language model) rather than one VLM class: any SigLIP-like
  tower and any LM with readable hidden states plug in, and a tiny random pair builds offline for the CPU demo.
- The language model keeps its own attention pattern: bidirectional for BERT-like encoders, causal for decoder LMs
  (π0 makes its prefix bidirectional by editing Gemma's mask, which is model-specific). The text comes last so a
  causal model's instruction tokens see the images and the state; the expert reads every prefix token anyway.
- Padding sits at the end of the prefix (right-padded text) with an attention mask, so positions are contiguous.

`language.fusion="late"` (issue 28's CPU lever) changes the last line: the language model reads the instruction
alone, once per distinct instruction of a batch (a frozen one once per instruction for the run), and the memory is
[images, state, hidden_states[hidden_layer] of the text] side by side; the focus backbone's FiLM condition is the mean
of those hidden states, as ACT's is of its text encoder's.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
import transformers
from torch import Tensor, nn

from models.common.adapters import adapt, base_model
from models.common.focus import FOCUS_SLOTS, FocusEncoder, PositionTokens, masked_mean, position_estimate_kwargs
from models.common.text import load_tokenizer, remembered_states
from models.pi.configuration_pi import PiConfig


def _load_config(path: str, what: str):
    try:
        return transformers.AutoConfig.from_pretrained(path)
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"cannot read a transformers config from {what}.name_or_path={path!r}: {err}") from err


def load_vision_tower(path: str) -> nn.Module:
    """A vision tower (e.g. SiglipVisionModel) from its own checkpoint or from a dual SigLIP / CLIP checkpoint."""
    config = _load_config(path, "vision")
    target = getattr(config, "vision_config", None) or config
    if not type(target).__name__.endswith("VisionConfig"):
        raise ValueError(
            f"vision.name_or_path={path!r} is a {config.model_type!r} checkpoint without a vision tower; allowed are "
            "vision towers (SiglipVisionModel, CLIPVisionModel) or dual checkpoints that hold one (SigLIP, CLIP)"
        )
    # SiglipVisionConfig -> SiglipVisionModel; for a dual checkpoint this loads only the vision half's weights.
    name = type(target).__name__.removesuffix("Config") + "Model"
    cls = getattr(transformers, name, None)
    if cls is None:
        raise ValueError(f"{path!r}: vision tower class {name} is not in this transformers version")
    return cls.from_pretrained(path)


def load_language_model(path: str, num_layers: int | None = None) -> nn.Module:
    """The base model (no LM head) of a language-model checkpoint, through AutoModel; with `num_layers`, only its
    first layers (the checkpoint's weights of the others are not loaded)."""
    config = _load_config(path, "language")
    if getattr(config, "text_config", None) is not None or getattr(config, "vision_config", None) is not None:
        raise ValueError(
            f"language.name_or_path={path!r} is a multi-modal {config.model_type!r} checkpoint; name its language "
            "model checkpoint (and the vision tower under vision.name_or_path) instead"
        )
    kwargs = {}
    if num_layers is not None:
        total = getattr(config, "num_hidden_layers", None)
        if not isinstance(total, int):
            raise ValueError(
                f"language.num_layers={num_layers}: {path!r} ({config.model_type!r}) has no num_hidden_layers to cut"
            )
        if num_layers > total:
            raise ValueError(f"language.num_layers={num_layers} is more than the {total} layers of {path!r}")
        kwargs["num_hidden_layers"] = num_layers
    try:
        # The weights of the layers cut off are "not used" by design: transformers' warning about them would be noise
        # (only then is it silenced; a full load still warns about weights it misses).
        verbosity = transformers.logging.get_verbosity()
        if kwargs:
            transformers.logging.set_verbosity_error()
        try:
            model = transformers.AutoModel.from_pretrained(path, **kwargs)
        finally:
            transformers.logging.set_verbosity(verbosity)
    except ValueError as err:
        raise ValueError(
            f"language.name_or_path={path!r}: AutoModel cannot build {config.model_type!r}: {err}"
        ) from None
    # A token embedding table, not e.g. a vision tower's patch convolution (AutoModel builds those too).
    embeddings = model.get_input_embeddings()
    if not isinstance(getattr(model.config, "hidden_size", None), int) or not isinstance(embeddings, nn.Embedding):
        raise ValueError(
            f"language model at {path!r} ({type(model).__name__}) has no hidden_size or no token embeddings; allowed "
            "are language models that take inputs_embeds and return hidden_states (Llama, Qwen2, Gemma, BERT, ...)"
        )
    return model


def resize_with_pad(images: Tensor, size: int) -> Tensor:
    """(B, 3, H, W) float in [0, 1] -> (B, 3, size, size): the longer side scaled to `size`, centred, black padding."""
    _, _, h, w = images.shape
    scale = size / max(h, w)
    nh, nw = max(1, round(h * scale)), max(1, round(w * scale))
    if (nh, nw) != (h, w):
        images = F.interpolate(images, size=(nh, nw), mode="bilinear", align_corners=False, antialias=scale < 1)
    top, left = (size - nh) // 2, (size - nw) // 2
    return F.pad(images, (left, size - nw - left, top, size - nh - top))


class PrefixEncoder(nn.Module):
    """forward(images, state, texts) -> memory (B, P, hidden_size), pad (B, P) bool (True = padding).

    images: one (B, 3, H, W) uint8 tensor per camera in `config.cameras` order; state: (B, state_dim) normalised;
    texts: B instructions. P = n_cameras * image tokens + 1 + the longest tokenised instruction.
    """

    def __init__(self, config: PiConfig):
        super().__init__()
        self.config = c = config
        self.tokenizer = load_tokenizer(c.language.tokenizer_name_or_path or c.language.name_or_path)
        self.tokenizer.padding_side = "right"  # padding at the end of the prefix; see the module docstring

        language = load_language_model(c.language.name_or_path, c.language.num_layers)
        self.width = int(language.config.hidden_size)
        self.focus = c.vision.backbone == "focus"
        # The oracle rung (issue 28, as ACT's): one token per object slot from its true position, no pixels.
        self.oracle = c.vision.backbone == "oracle"
        # A vision part trained from scratch with the rest: no checkpoint, no adapter mode, no projector.
        self.own_vision = self.focus or self.oracle
        if self.oracle:
            vision, self.position_tokens = None, PositionTokens(self.width)
            self.image_tokens, self.vision_image_size = len(FOCUS_SLOTS), 0
        elif self.focus:
            v = c.vision
            vision = FocusEncoder(
                self.width, self.width, len(c.cameras), v.channels, v.map_pool, v.use_tsa, v.tsa_temperature,
                v.tsa_kernel_size, v.position_tokens, v.peak_window, c.localization.object_embedding_weight > 0,
                robot_slot=v.robot_slot, state_dim=c.state_dim if v.position_state else 0,
                position_swap=v.position_swap,
                **position_estimate_kwargs(v, c.cameras),
            )  # fmt: skip
            with torch.no_grad():  # the token count at the camera resolution
                zeros = [torch.zeros(1, 3, *c.image_size)] * len(c.cameras)
                tokens, _, _ = vision(zeros, None, state=torch.zeros(1, c.state_dim) if v.position_state else None)
            # Per camera, for the prefix budget below (the K position tokens counted with the cameras').
            self.image_tokens = -(-int(tokens.shape[1]) // len(c.cameras))
            self.vision_image_size = 0
        else:
            vision = load_vision_tower(c.vision.name_or_path)
            self.vision_image_size = int(getattr(vision.config, "image_size", 0) or 0)
            if self.vision_image_size < 1:
                raise ValueError(f"vision tower at {c.vision.name_or_path!r} has no config.image_size")
            with torch.no_grad():  # one dry run: the token count of any tower (CLS token or not), and that it works
                out = vision(pixel_values=torch.zeros(1, 3, self.vision_image_size, self.vision_image_size))
            hidden = getattr(out, "last_hidden_state", None)
            if hidden is None or hidden.ndim != 3:
                raise ValueError(f"vision tower at {c.vision.name_or_path!r} returns no per-patch last_hidden_state")
            self.image_tokens, vision_width = int(hidden.shape[1]), int(hidden.shape[2])
        n_layers = getattr(language.config, "num_hidden_layers", None)
        if isinstance(n_layers, int) and not -(n_layers + 1) <= c.language.hidden_layer <= n_layers:
            raise ValueError(
                f"language.hidden_layer={c.language.hidden_layer} is outside the {n_layers + 1} hidden states of "
                f"{c.language.name_or_path!r} (embeddings + {n_layers} layers)"
            )
        self.late = c.language.fusion == "late"
        image_tokens = self.image_tokens if self.oracle else len(c.cameras) * self.image_tokens
        self.max_prefix = image_tokens + 1 + c.language.max_length
        context = getattr(language.config, "max_position_embeddings", None)
        if isinstance(context, int) and self.late and c.language.max_length > context:
            raise ValueError(
                f"language.max_length={c.language.max_length} is longer than the language model's context of "
                f"{context} (max_position_embeddings)"
            )
        if isinstance(context, int) and not self.late and self.max_prefix > context:
            raise ValueError(
                f"the prefix can be {self.max_prefix} tokens ({image_tokens} image or position tokens + 1 state + "
                f"language.max_length={c.language.max_length}), longer than the language model's "
                f"context of {context} (max_position_embeddings); use fewer cameras, a smaller vision image_size or "
                "a shorter max_length"
            )

        lora = lambda part: dict(  # noqa: E731
            lora_r=part.lora_r, lora_alpha=part.lora_alpha, lora_dropout=part.lora_dropout,
            target_modules=part.target_modules,
        )  # fmt: skip
        if self.own_vision:
            self.vision, self.vision_targets = vision, None
        else:
            self.vision, self.vision_targets = adapt(vision, c.vision.mode, **lora(c.vision))
        self.language, self.language_targets = adapt(language, c.language.mode, **lora(c.language))

        # The "multi-modal projector" and camera embeddings of the SigLIP path (the focus encoder has its own).
        self.image_proj = None if self.own_vision else nn.Linear(vision_width, self.width)
        self.camera_embed = None if self.own_vision else nn.Parameter(torch.randn(len(c.cameras), self.width) * 0.02)
        self.state_proj = nn.Linear(c.max_state_dim, self.width)
        self.register_buffer("image_mean", torch.tensor(c.vision.image_mean).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("image_std", torch.tensor(c.vision.image_std).view(1, 3, 1, 1), persistent=False)
        # fusion="late" with a frozen language model: each instruction's real-token hidden states, computed once (the
        # model is a fixed function of the string). Loading weights forgets them: they may be other weights.
        self._frozen_text: dict[str, Tensor] = {}
        self.register_load_state_dict_post_hook(lambda module, keys: module._frozen_text.clear())

    def train(self, mode: bool = True):
        super().train(mode)
        for part, module in ((self.config.vision, self.vision), (self.config.language, self.language)):
            if module is not None and part.mode == "frozen" and not (module is self.vision and self.own_vision):
                module.eval()  # a frozen model's features are a fixed function of its input: no dropout
        return self

    def pretrained_parameters(self, mode: str) -> list[nn.Parameter]:
        """Trainable parameters of the vision tower and language model that are in `mode`."""
        out = []
        for part, module in ((self.config.vision, self.vision), (self.config.language, self.language)):
            if module is self.vision and self.own_vision:
                continue  # trained from scratch with the rest ("other")
            if part.mode == mode:
                out.extend(p for p in module.parameters() if p.requires_grad)
        return out

    def encode_focus(
        self, images: list[Tensor], cond: Tensor, state: Tensor, teacher: Tensor | None = None,
        as_rendered: Tensor | None = None,
    ) -> tuple[Tensor, dict]:
        """The focus path: one (B, 3, H, W) uint8 tensor per camera, cond (B, width), state (B, state_dim) -> tokens
        (B, T, width) with their 2-D / slot positions added (the language model numbers its inputs itself), and the
        encoder's aux dict. teacher: the true slots (B, K, 4) for vision.position_teacher, in training only;
        as_rendered: (B,) bool, the samples vision.gripper_swap may pair, in training only."""
        v = self.config.vision
        pixels = [(self._unit(i) - self.image_mean) / self.image_std for i in images]
        teacher_prob = v.position_teacher if self.training else 0.0
        state = state if v.position_state else None
        tokens, pos, aux = self.vision(
            pixels, cond, teacher=teacher, teacher_prob=teacher_prob, state=state, as_rendered=as_rendered
        )
        return tokens + pos, aux

    def _unit(self, images: Tensor) -> Tensor:
        pixels = images.to(self.image_mean.device)
        return pixels.float() / 255.0 if pixels.dtype == torch.uint8 else pixels.float()

    def encode_images(self, images: list[Tensor]) -> Tensor:
        """One (B, 3, H, W) uint8 tensor per camera -> (B, n_cam * image_tokens, width); all cameras in one call."""
        b = images[0].shape[0]
        pixels = self._unit(torch.cat(images, 0))
        pixels = (resize_with_pad(pixels, self.vision_image_size) - self.image_mean) / self.image_std
        with torch.set_grad_enabled(torch.is_grad_enabled() and self.config.vision.mode != "frozen"):
            hidden = self.vision(pixel_values=pixels).last_hidden_state  # (n_cam * B, N, Hv)
        tokens = self.image_proj(hidden).view(len(images), b, self.image_tokens, self.width)
        tokens = tokens + self.camera_embed[:, None, None, :].to(tokens.dtype)
        return tokens.permute(1, 0, 2, 3).reshape(b, len(images) * self.image_tokens, self.width)

    def tokenize(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """texts: B strings -> input_ids (B, L), attention_mask (B, L) on the module's device."""
        batch = self.tokenizer(
            list(texts), padding="longest", truncation=True, max_length=self.config.language.max_length,
            return_tensors="pt",
        )  # fmt: skip
        device = self.state_proj.weight.device
        return batch["input_ids"].to(device), batch["attention_mask"].to(device)

    def _hidden_state(self, out) -> Tensor:
        """The language model's output -> hidden_states[language.hidden_layer]; a clear error if it has none."""
        hidden_states = getattr(out, "hidden_states", None)
        if not hidden_states:
            raise ValueError(
                f"language model at {self.config.language.name_or_path!r} returned no hidden_states "
                f"(got {type(out).__name__}); allowed are models that honour output_hidden_states=True"
            )
        return hidden_states[self.config.language.hidden_layer]

    def _instruction_states(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """U distinct strings -> the language model's hidden states of them alone (U, L, width), mask (U, L)."""
        input_ids, attention_mask = self.tokenize(texts)
        with torch.set_grad_enabled(torch.is_grad_enabled() and self.config.language.mode != "frozen"):
            out = self.language(input_ids=input_ids, attention_mask=attention_mask, output_hidden_states=True)
        return self._hidden_state(out), attention_mask

    def encode_instructions(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """fusion="late": B strings -> hidden states (B, L, width), pad (B, L) bool (True = padding). The model runs
        once per distinct string (a batch holds a handful: one per sub-task); a frozen one once per string for the
        run. Real tokens do not depend on the padding (the attention mask keeps them from attending to it)."""
        unique = list(dict.fromkeys(texts))
        if self.config.language.mode == "frozen":
            device = self.state_proj.weight.device
            hidden, attention_mask = remembered_states(self._frozen_text, unique, self._instruction_states, device)
        else:
            hidden, attention_mask = self._instruction_states(unique)
        row = {text: i for i, text in enumerate(unique)}
        index = torch.tensor([row[t] for t in texts], device=hidden.device)
        return hidden.index_select(0, index), attention_mask.index_select(0, index) == 0

    def forward(
        self,
        images: list[Tensor],
        state: Tensor,
        texts: list[str],
        aux: dict | None = None,
        teacher: Tensor | None = None,
        privileged: Tensor | None = None,
        as_rendered: Tensor | None = None,
    ) -> tuple[Tensor, Tensor]:
        """aux: a dict to receive the focus encoder's outputs (for the localisation losses); teacher: the true slots
        for vision.position_teacher (training only); privileged: the true slots (B, K, 4) the oracle reads instead of
        images (always); as_rendered: the samples vision.gripper_swap may pair (training only)."""
        c = self.config
        b = state.shape[0]
        if self.late:
            text, text_pad = self.encode_instructions(texts)
        else:
            input_ids, text_mask = self.tokenize(texts)
            text, text_pad = base_model(self.language).get_input_embeddings()(input_ids), text_mask == 0
        if self.oracle:
            if privileged is None:
                raise ValueError("the oracle policy needs the true object positions (focus.positions, focus.present)")
            tokens, pos = self.position_tokens(privileged.to(self.state_proj.weight.dtype))
            visual = tokens + pos
        elif self.focus:
            # FiLM from the mean over the instruction's real tokens: its input embeddings before the language model
            # (joint), or its hidden states (late).
            visual, focus_aux = self.encode_focus(images, masked_mean(text, text_pad), state, teacher, as_rendered)
            if aux is not None:
                aux.update(focus_aux)
        else:
            visual = self.encode_images(images)
        text = text.to(visual.dtype)
        padded_state = F.pad(state, (0, c.max_state_dim - state.shape[1]))
        state_token = self.state_proj(padded_state.to(visual.dtype))[:, None]
        embeds = torch.cat([visual, state_token, text], dim=1)
        pad = torch.cat([torch.zeros(b, visual.shape[1] + 1, dtype=torch.bool, device=text_pad.device), text_pad], 1)
        if self.late:
            return embeds, pad
        out = self.language(inputs_embeds=embeds, attention_mask=(~pad).long(), output_hidden_states=True)
        return self._hidden_state(out), pad


__all__ = ["PrefixEncoder", "load_language_model", "load_vision_tower", "resize_with_pad"]
