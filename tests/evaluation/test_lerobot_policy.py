"""A policy of LeRobot's own (its `pretrained_model` folder, as `lerobot-train` writes it) rolled out by evaluate."""

import json

import numpy as np
import pytest
import torch

from data.sim.config import EnvConfig
from evaluation.config import EvalConfig
from evaluation.lerobot_policy import LeRobotPolicy, is_lerobot_folder, lerobot_record
from evaluation.run import evaluate_policy


@pytest.fixture(scope="module")
def lerobot_act(tmp_path_factory):
    """A small, randomly initialised LeRobot ACT for the tabletop's top camera and 4-d state, saved with its
    processors the way lerobot-train saves a checkpoint."""
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    torch.manual_seed(0)
    config = ACTConfig(
        input_features={
            "observation.images.top": PolicyFeature(FeatureType.VISUAL, (3, 96, 128)),
            "observation.state": PolicyFeature(FeatureType.STATE, (4,)),
        },
        output_features={"action": PolicyFeature(FeatureType.ACTION, (4,))},
        chunk_size=4, n_action_steps=4, dim_model=32, n_heads=2, dim_feedforward=64, n_encoder_layers=1,
        n_decoder_layers=1, use_vae=False, pretrained_backbone_weights=None, device="cpu",
    )
    stats = {
        "observation.images.top": {"mean": np.full((3, 1, 1), 0.5), "std": np.full((3, 1, 1), 0.25)},
        "observation.state": {"mean": np.array([0.0, 0.0, 0.1, 0.3]), "std": np.array([0.1, 0.1, 0.05, 0.4])},
        "action": {"mean": np.array([0.0, 0.0, 0.1, 0.3]), "std": np.array([0.1, 0.1, 0.05, 0.4])},
    }
    folder = tmp_path_factory.mktemp("lerobot") / "pretrained_model"
    ACTPolicy(config).save_pretrained(folder)
    pre, post = make_pre_post_processors(config, dataset_stats=stats)
    pre.save_pretrained(folder)
    post.save_pretrained(folder)
    return folder


def test_a_lerobot_folder_is_told_from_an_export(lerobot_act, tmp_path):
    assert is_lerobot_folder(lerobot_act)
    (tmp_path / "config.json").write_text(json.dumps({"format_version": 2, "policy": "act"}))
    assert not is_lerobot_folder(tmp_path)  # our export: no `type`, no processors
    record = lerobot_record(lerobot_act)
    assert record["policy"] == "lerobot:act"
    assert record["config"]["cameras"] == ["top"] and record["config"]["image_size"] == [96, 128]


def test_it_acts_through_its_own_processors(lerobot_act):
    policy = LeRobotPolicy(lerobot_act)
    policy.reset(plan=["grasp the red cube", "place it in the blue bowl"])
    obs = {"observation.images.top": np.zeros((96, 128, 3), np.uint8),
           "observation.state": np.array([0.0, 0.0, 0.1, 0.0], np.float32)}
    actions = np.stack([policy(obs) for _ in range(5)])
    assert actions.shape == (5, 4) and np.isfinite(actions).all()
    # Unnormalised by its postprocessor: a random head's outputs come back on the action's scale, around its mean.
    assert np.abs(actions[:, 2] - 0.1).max() < 1.0
    assert policy.done and policy.subtask_index == 0


def test_evaluate_rolls_it_out_beside_ours(lerobot_act, tmp_path):
    cfg = EvalConfig(episodes=1, presets=["clean"], max_steps=6, workers=1, videos=0, trajectory_steps=5)
    metrics = json.loads(evaluate_policy(lerobot_act, cfg, EnvConfig(cameras=["top"]), tmp_path / "eval").read_text())
    assert metrics["policy"] == "lerobot:act" and metrics["policy_config"]["cameras"] == ["top"]
    assert metrics["presets"]["clean"]["episodes"] == 1 and metrics["presets"]["clean"]["episode_steps"] == 6
    assert "trajectory" not in metrics  # the naive-vs-align plot is ours: skipped for a LeRobot policy
