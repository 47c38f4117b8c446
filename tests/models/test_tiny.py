"""The one table of tiny sizes (models/tiny.py): valid configs of both policies, and a merge that keeps the rest."""

from __future__ import annotations

import dataclasses

import pytest

from models.tiny import TINY_ACT, TINY_POLICIES, tiny_policy, with_tiny_sizes

SHAPES = {"cameras": ["top"], "state_dim": 4, "action_dim": 3, "image_size": [32, 32]}


def test_tiny_sizes_make_valid_configs_of_every_policy():
    from models.policy import POLICIES, available_policies

    assert set(TINY_POLICIES) == set(available_policies())
    pretrained = {"vision": {"name_or_path": "vision"}, "language": {"name_or_path": "language"}}  # never loaded
    for name, cls in POLICIES.items():
        settings = with_tiny_sizes({"name": name, **SHAPES, **(pretrained if name == "pi" else {})})
        settings.pop("name")
        config = cls.config_class(**settings)
        fields = dataclasses.asdict(config)
        for key, value in tiny_policy(name).items():
            if isinstance(value, dict):
                assert value.items() <= fields[key].items(), (name, key)
            else:
                assert fields[key] == value, (name, key)


def test_with_tiny_sizes_merges_key_by_key_and_copies():
    settings = {"name": "pi", "expert": {"dim": 256, "dropout": 0.1}, "language": {"name_or_path": "x"}, "seed": 3}
    out = with_tiny_sizes(settings)
    assert out["expert"] == {"dim": 32, "n_layers": 1, "n_heads": 2, "dim_feedforward": 64, "dropout": 0.1}
    assert out["language"]["name_or_path"] == "x" and out["language"]["max_length"] == 16 and out["seed"] == 3
    assert settings["expert"]["dim"] == 256  # the input is left as it was
    out["expert"]["dim"] = 1
    tiny_policy("act")["dim_model"] = 1
    assert TINY_POLICIES["pi"]["expert"]["dim"] == 32 and TINY_ACT["dim_model"] == 32  # and so is the table


def test_unknown_policy_names_the_known_ones():
    with pytest.raises(ValueError, match=r"no tiny sizes for policy 'diffusion'; known: \['act', 'pi'\]"):
        with_tiny_sizes({"name": "diffusion"})
