"""Tiny offline text models (sizes: models/tiny.py): a WordLevel tokenizer + random SigLIP / BERT weights saved with
save_pretrained."""

import pytest
import torch
from tokenizers import Tokenizer, models, pre_tokenizers
from transformers import (
    BertConfig,
    BertModel,
    PreTrainedTokenizerFast,
    SiglipConfig,
    SiglipModel,
    SiglipTextConfig,
    SiglipTextModel,
)

from models.tiny import TINY_BERT, TINY_SIGLIP_TEXT, TINY_SIGLIP_VISION

WORDS = "pick place open close the a red blue green cube balance drawer on in to of up".split()
PAD, UNK = "[PAD]", "[UNK]"


def _save_tokenizer(folder) -> int:
    """Save a whitespace WordLevel tokenizer into folder; returns its vocab size (pad id 0)."""
    vocab = {PAD: 0, UNK: 1, **{w: i + 2 for i, w in enumerate(WORDS)}}
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token=UNK))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    PreTrainedTokenizerFast(tokenizer_object=tok, pad_token=PAD, unk_token=UNK).save_pretrained(folder)
    return len(vocab)


@pytest.fixture
def save_tokenizer():
    """The function that writes the tiny tokenizer into a folder."""
    return _save_tokenizer


def tiny_siglip_text_config(vocab_size: int) -> SiglipTextConfig:
    return SiglipTextConfig(
        vocab_size=vocab_size, pad_token_id=0, bos_token_id=None, eos_token_id=None, **TINY_SIGLIP_TEXT
    )


@pytest.fixture(scope="session")
def siglip_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny_siglip_text")
    vocab_size = _save_tokenizer(folder)
    torch.manual_seed(0)
    SiglipTextModel(tiny_siglip_text_config(vocab_size)).save_pretrained(folder)
    return str(folder)


@pytest.fixture(scope="session")
def siglip_full_folder(tmp_path_factory):
    """A dual SiglipModel checkpoint (text + vision), as google/siglip* hub folders are."""
    folder = tmp_path_factory.mktemp("tiny_siglip_full")
    vocab_size = _save_tokenizer(folder)
    text = tiny_siglip_text_config(vocab_size).to_dict()
    vision = {**TINY_SIGLIP_VISION, "patch_size": 16}
    torch.manual_seed(0)
    SiglipModel(SiglipConfig(text_config=text, vision_config=vision)).save_pretrained(folder)
    return str(folder)


@pytest.fixture(scope="session")
def bert_folder(tmp_path_factory):
    """BERT-like (MiniLM is a BertModel) with its pooler, which must get no adapters and no gradients."""
    folder = tmp_path_factory.mktemp("tiny_bert")
    vocab_size = _save_tokenizer(folder)
    torch.manual_seed(0)
    config = BertConfig(vocab_size=vocab_size, pad_token_id=0, **TINY_BERT)
    BertModel(config).save_pretrained(folder)
    return str(folder)
