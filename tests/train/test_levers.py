"""train/levers.py: the main job's object-centric levers turned off, in one line, on data that cannot feed them."""

from pathlib import Path

import pytest
from helpers.config import compose_config as _compose

from data.training.config import validate_training_set
from train.levers import data_feeds_the_levers, drop_levers


def test_dropping_the_levers_gives_the_full_view_job_but_the_appearance_augmentation(capsys):
    main, plain = _compose(), _compose("object_centric=none")
    assert main.fit.adapt_levers and not plain.fit.adapt_levers
    fit_cfg, policy, changes = drop_levers(main.fit, dict(main.policy), "act", "masks from dataset_key")
    assert fit_cfg.data.augment.ops == ["photometric", "geometric"]  # they read no mask
    assert fit_cfg.data.referral == 0.0 and fit_cfg.data.augment.robot_table == 0.0
    assert policy["vision"] == plain.policy["vision"]  # every vision lever back at configs/policy/act.yaml's value
    assert {k: v for k, v in policy.items() if k != "vision"} == {
        k: v for k, v in plain.policy.items() if k != "vision"
    }
    assert any(c.startswith("fit.data.referral 0.5 -> 0.0") for c in changes)
    assert any(c.startswith("policy.vision.table_lift top -> None") for c in changes)
    line = capsys.readouterr().out.strip()
    assert line.count("\n") == 0 and "(masks from dataset_key)" in line and "object_centric=none" in line


def test_dropping_the_levers_turns_the_referral_draw_off_with_the_referrals(capsys):
    # The look-alike draw needs referrals (fit.data.referral > 0) and named, coloured objects: off with them.
    main = _compose("fit.data.referral_related=true", "fit.data.referral_lookalikes=1.0", "fit.data.lookalike_repeat=3")
    fit_cfg, _, changes = drop_levers(main.fit, dict(main.policy), "act", "no ground_truth.object_positions")
    data = fit_cfg.data
    draw = (data.referral, data.referral_related, data.referral_lookalikes, data.lookalike_repeat)
    assert draw == (0.0, False, 0.0, 1)
    assert {"fit.data.referral_related True -> False", "fit.data.lookalike_repeat 3 -> 1"} <= set(changes)
    validate_training_set(data)  # what is left is a valid training set
    capsys.readouterr()


def test_nothing_to_drop_without_the_levers(capsys):
    plain = _compose("object_centric=none")
    fit_cfg, policy, changes = drop_levers(plain.fit, dict(plain.policy), "act", "why")
    assert changes == [] and fit_cfg == plain.fit and policy["vision"] == plain.policy["vision"]
    assert capsys.readouterr().out == ""
    assert drop_levers(plain.fit, {}, "pi", "why")[2] == []  # a policy with no levers file


@pytest.fixture(scope="module")
def segmented(tmp_path_factory) -> dict[str, Path]:
    from helpers.datasets import small_segmented

    return small_segmented(tmp_path_factory.mktemp("levers"), episodes=1)


def test_the_tabletop_s_segmented_data_feeds_the_levers(segmented):
    collect, segment = segmented["collect"], segmented["segment"]
    assert data_feeds_the_levers(collect, segment) == (True, "")
    feeds, lacks = data_feeds_the_levers(collect, None)
    assert not feeds and lacks == "no stage=segment output"
