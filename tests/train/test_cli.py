"""The Hydra entry point, composed in-process and run end to end in a subprocess."""

from pathlib import Path

import pytest
from helpers.config import compose_config
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from train.config import Config, Stage, register_configs

ROOT = Path(__file__).resolve().parents[2]


def test_compose_gives_typed_config():
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = compose("config", overrides=["stage=collect", "collect.episodes=3", "seed=5"])
    obj = OmegaConf.to_object(cfg)
    assert isinstance(obj, Config)
    assert obj.stage is Stage.collect and obj.collect.episodes == 3 and obj.seed == 5


def test_the_main_job_trains_act_with_the_object_centric_levers_and_none_turns_them_off():
    main, plain = compose_config(), compose_config("object_centric=none")
    data, vision = main.fit.data, main.policy["vision"]  # the policy block stays a dict (each policy types its own)
    assert sorted(data.augment.ops) == sorted(["background", "table", "distractors", "photometric", "geometric"])
    assert data.augment.robot_table == 0.5 and data.referral == 0.5
    assert vision["table_lift"] == "top" and vision["table_lift_relative"] and vision["robot_slot"]
    assert vision["wrist_ray"] == "wrist" and vision["gripper_swap"] == 0.5 and vision["robot_window"] == 13
    # object_centric=none is the full-view main job: nothing but the levers differs
    assert plain.fit.data.augment.ops == [] and plain.fit.data.referral == 0.0
    assert plain.policy["vision"]["table_lift"] is None and plain.policy["vision"]["gripper_swap"] == 0.0
    assert (main.collect, main.fit.steps, main.eval.presets) == (plain.collect, plain.fit.steps, plain.eval.presets)


def test_a_policy_without_levers_composes_as_configured():
    """The levers are selected by the policy's name (configs/object_centric/<policy>.yaml): π has none, so
    `policy=pi` gets no ACT-only setting (a referral would be refused for it)."""
    pi = compose_config("policy=pi")
    assert pi.fit.data.referral == 0.0 and pi.fit.data.augment.ops == []


def test_compose_rejects_unknown_stage_and_key():
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        with pytest.raises(Exception, match="stage"):
            compose("config", overrides=["stage=fly"])
        with pytest.raises(Exception, match="colect"):
            compose("config", overrides=["colect.episodes=3"])
        with pytest.raises(Exception, match="episodes"):
            compose("config", overrides=["collect.episodes=many"])


@pytest.mark.parametrize("plus", ["", "+"])
def test_a_camera_s_mask_key_is_set_as_the_readme_writes_it(plus):
    """segment.mask_keys is keyed by the user's camera names: `segment.mask_keys.<cam>=KEY` (the README's form) and
    Hydra's `+` form both set it; a misspelt setting beside it is still refused."""
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = compose("config", overrides=[f"{plus}segment.mask_keys.front=observation.images.front_target_mask"])
        with pytest.raises(Exception, match="mask_kes"):
            compose("config", overrides=["segment.mask_kes.front=x"])
    assert OmegaConf.to_object(cfg).segment.mask_keys == {"front": "observation.images.front_target_mask"}


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "collect.task=juggle",
            "collect.task='juggle' is not a task family; allowed: pick_place, stack, two_pick_place",
        ),
        ("collect.episodes=0", "collect.episodes=0 must be at least 1"),
        ("env.height=8", "env.height=8 is out of range; allowed: 32..1024"),
        ("env.width=4096", "env.width=4096 is out of range; allowed: 32..1024"),
        ("env.n_distractors=9", "env.n_distractors=9 is out of range; allowed: 0..8"),
        ("collect.shift=fog", "collect.shift='fog' is not a shift preset"),
    ],
)
@pytest.mark.slow
def test_bad_input_stops_with_one_line(tmp_path, train_cli, override, message):
    proc = train_cli("stage=collect", f"workdir={tmp_path / 'w'}", override, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: {message}"), proc.stderr
    assert not (tmp_path / "w" / "collect").exists()
    assert not list((tmp_path / "w").glob(".collect.tmp-*"))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("policy.vision.backbone=vgg", "policy: invalid ActConfig: vision.backbone must be one of"),
        ("fit.data.shift_pad=-1", "fit.data.shift_pad=-1 is out of range; allowed: an integer >= 0"),
        ("fit.data.shift_pad=40", "fit.data.shift_pad=40 is out of range; allowed: an integer in 0..24"),
        ("policy.localization.weight=-1", "policy: invalid ActConfig: localization.weight"),
        ("fit.rollout_every=-1", "fit.rollout_every=-1 must be >= 0"),
        ("policy.vision.peak_window=-1", "policy: invalid ActConfig: vision.peak_window must be an integer >= 0"),
        (
            "policy.vision.peak_window=[5]",
            "policy: invalid ActConfig: vision.peak_window must be an integer >= 0 or a list of one per camera (2)",
        ),
        ("fit.steps=0", "fit.steps=0 must be >= 1"),
        ("eval.episodes=0", "eval.episodes=0 must be at least 1"),
        ("eval.execution=jump", "eval.execution='jump' is not valid; allowed: naive, ensemble, align, shift"),
        ("segment.masks=magic", "segment.masks='magic' is invalid; allowed: auto, sim, dataset_key, sam"),
    ],
)
@pytest.mark.slow
def test_bad_settings_stop_stage_all_before_collect(tmp_path, train_cli, override, message):
    proc = train_cli("stage=all", f"workdir={tmp_path / 'w'}", override, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: {message}"), proc.stderr
    assert not (tmp_path / "w" / "collect").exists()


def test_foreign_output_folder_stops(tmp_path, train_cli):
    (tmp_path / "w" / "collect").mkdir(parents=True)
    (tmp_path / "w" / "collect" / "notes.txt").write_text("mine")
    proc = train_cli("stage=collect", f"workdir={tmp_path / 'w'}", "debug=true", cwd=tmp_path)
    assert proc.returncode == 2
    assert "is not a completed 'collect' output" in proc.stderr
    assert (tmp_path / "w" / "collect" / "notes.txt").read_text() == "mine"


@pytest.mark.slow
def test_a_malformed_dataset_is_one_line_naming_episode_frame_and_key(tmp_path, train_cli):
    from helpers.datasets import put_nan_in_action

    from data.collect.demonstrations import CollectConfig, collect_demonstrations
    from data.sim.config import EnvConfig

    root = tmp_path / "demos"
    collect_demonstrations(root, CollectConfig(episodes=2, workers=0, contact_sheet=False), EnvConfig(), seed=3)
    put_nan_in_action(root, episode=1, frame=4, dim=0)
    # A dataset without stage=segment's output: the policy trains without localisation targets.
    no_targets = ("policy.localization.enabled=false", "policy.vision.position_teacher=0")
    overrides = (f"workdir={tmp_path / 'w'}", f"fit.dataset={root}", "debug=true", *no_targets)
    proc = train_cli("stage=fit", *overrides, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0] == f"error: {root}: episode 1, frame 4: non-finite value in 'action' (dimension 0: nan)"


def test_the_main_job_s_last_line_states_every_preset_clean_first(tmp_path):
    import json

    from train.stages import summary_line

    def preset(k, n, lo, hi):
        return {"successes": k, "episodes": n, "success_rate": k / n, "success_ci95": [lo, hi]}

    presets = {"all": preset(26, 50, 0.38, 0.65), "clean": preset(41, 50, 0.69, 0.9)}
    metrics = {"env": {"task": "pick_place"}, "presets": presets}
    path = tmp_path / "metrics.json"
    path.write_text(json.dumps(metrics))
    line = summary_line(path, 1290.0)
    assert line.startswith(
        "[all] pick_place success on clean: 41/50 = 0.82 [95 % Wilson 0.69-0.90], all: 26/50 = 0.52 [0.38-0.65]; "
        "stages took 21.5 min on "
    ), line
