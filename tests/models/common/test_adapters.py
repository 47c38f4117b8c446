"""DoRA adapters merged for inference: the same function, with no adapter left to recompute."""

import pytest
import torch
from peft.tuners.lora import LoraLayer
from transformers import BertModel

from models.common.adapters import adapt, merge_adapters


def _trained_looking_dora(bert_folder) -> torch.nn.Module:
    """A tiny BERT with DoRA whose adapters are far from their initialisation (B = 0 would make merging trivial)."""
    model, targets = adapt(BertModel.from_pretrained(bert_folder), "dora", lora_r=4)
    generator = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for name, p in model.named_parameters():
            if "lora_" in name:
                p.add_(0.3 * torch.randn(p.shape, generator=generator))
    assert targets
    return model.eval()


def test_merged_dora_computes_the_same_function_without_adapter_work(bert_folder):
    model = _trained_looking_dora(bert_folder)
    ids = torch.randint(2, 19, (2, 7), generator=torch.Generator().manual_seed(1))
    mask = torch.ones_like(ids)
    with torch.no_grad():
        before = model(input_ids=ids, attention_mask=mask).last_hidden_state
    layers = [m for m in model.modules() if isinstance(m, LoraLayer)]
    assert merge_adapters(model) == len(layers) > 0
    assert all(m.merged for m in layers)
    with torch.no_grad():
        after = model(input_ids=ids, attention_mask=mask).last_hidden_state
    # Same outputs to float precision, and the adapters really moved them (a merge of nothing would pass too).
    torch.testing.assert_close(after, before, rtol=1e-4, atol=1e-5)
    base = BertModel.from_pretrained(bert_folder).eval()
    with torch.no_grad():
        plain = base(input_ids=ids, attention_mask=mask).last_hidden_state
    assert (plain - before).abs().max() > 1e-2
    # Merged layers skip the adapter branch: its weights no longer take part in the forward pass.
    with torch.no_grad():
        for name, p in model.named_parameters():
            if "lora_" in name:
                p.zero_()
        again = model(input_ids=ids, attention_mask=mask).last_hidden_state
    torch.testing.assert_close(again, after)
    assert merge_adapters(model) == 0  # already merged: nothing is merged twice


@pytest.mark.parametrize("mode", ["frozen", "full"])
def test_a_model_without_adapters_is_left_alone(bert_folder, mode):
    model, _ = adapt(BertModel.from_pretrained(bert_folder), mode)
    state = {k: v.clone() for k, v in model.state_dict().items()}
    assert merge_adapters(model) == 0
    assert all(torch.equal(state[k], v) for k, v in model.state_dict().items())
