"""The aloha world's settings checks and its missing-extra error: these run whether or not gym-aloha is installed."""

import sys

import pytest

from data.aloha import AlohaUnavailableError, require_aloha
from data.collect.demonstrations import CollectConfig
from data.errors import ConfigError
from data.sim.config import EnvConfig
from train.stages import check_collect


def test_a_missing_extra_is_one_line_naming_the_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "gym_aloha", None)  # what `import gym_aloha` sees when it is not installed
    with pytest.raises(AlohaUnavailableError, match=r"pip install -e \.\[aloha\]"):
        require_aloha()


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"world": "mars"}, "collect.world='mars' is not a world; allowed: tabletop, aloha"),
        ({"world": "aloha", "task": "pick_place"},
         "collect.task='pick_place' is not a task of collect.world=aloha; allowed: transfer_cube"),
        ({"world": "aloha", "task": "transfer_cube", "shift": "distractors"},
         "collect.shift='distractors' is not an aloha look; allowed: clean, table, lighting, all"),
    ],
)
def test_collect_refuses_what_the_world_lacks(settings, message):
    with pytest.raises(ConfigError, match=message):
        check_collect(CollectConfig(**settings), EnvConfig(cameras=["top"]))


def test_aloha_cameras_are_gym_aloha_s():
    aloha = CollectConfig(world="aloha", task="transfer_cube")
    check_collect(aloha, EnvConfig(cameras=["top", "left_wrist"]))
    with pytest.raises(ConfigError, match=r"env.cameras=\['wrist'\] is not valid for collect.world=aloha"):
        check_collect(aloha, EnvConfig(cameras=["wrist"]))
    check_collect(CollectConfig(), EnvConfig(cameras=["wrist"]))  # the tabletop's own camera


def test_the_tabletop_s_settings_record_has_no_world(tmp_path):
    """Outputs collected before `collect.world` existed stay reusable: the tabletop's record leaves it out."""
    from train.config import Config
    from train.stages import collect_settings

    assert "world" not in collect_settings(Config())["collect"]
    aloha = Config()
    aloha.collect.world, aloha.collect.task = "aloha", "transfer_cube"
    assert collect_settings(aloha)["collect"]["world"] == "aloha"
