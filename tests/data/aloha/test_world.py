"""gym-aloha's transfer-cube world: the scripted expert, the adapter env and the recorder (skipped without the extra:
`pip install -e .[aloha]`)."""

import numpy as np
import pytest

pytest.importorskip("gym_aloha")
pytest.importorskip("dm_control")

from data.aloha.env import AlohaTransferCubeEnv  # noqa: E402
from data.aloha.expert import expert_joint_trajectory  # noqa: E402
from data.aloha.physics import contact_reward, cube_pose, make_task_env, reset_task_env  # noqa: E402
from data.keys import OBS_STATE, ROBOT_INSTANCE, image_key  # noqa: E402


@pytest.mark.parametrize("seed", [0, 7, 21])
def test_the_expert_hands_the_cube_over_in_the_joint_task(seed):
    """Planned in the mocap task, replayed as joint targets in the joint task (what a policy drives), the expert's
    episode reaches gym-aloha's success reward: the left gripper holds the cube off the table."""
    pose = cube_pose(seed)
    actions, _ = expert_joint_trajectory(pose, np.random.default_rng(seed))
    assert actions.shape == (400, 14) and np.all((actions[:, [6, 13]] >= 0) & (actions[:, [6, 13]] <= 1))
    env = make_task_env()
    reset_task_env(env, pose)
    rewards = []
    for action in actions:
        env.step(action)
        rewards.append(contact_reward(env))
    assert max(rewards) == 4 and rewards[-1] == 4, rewards[::25]
    assert rewards.index(2) < rewards.index(4)  # lifted by the right arm first


def test_the_mocap_welds_hold_the_grippers_on_their_targets():
    """gym-aloha's welds, as its MJCF has them under MuJoCo 3, let the grippers trail their targets by centimetres;
    ours hold them within a few millimetres while the arm moves."""
    from data.aloha.expert import arm_frames, interpolate, plan_waypoints

    env = make_task_env(end_effector=True)
    pose = cube_pose(3)
    reset_task_env(env, pose)
    left, right = arm_frames(env.physics)
    left_wp, right_wp = plan_waypoints(pose[:3], left, right, np.random.default_rng(0), 0.0)
    errors = []
    for t in range(100):  # the right arm travels to above the cube
        command = [np.concatenate([f.mocap(*interpolate(w, t)[:2]), [interpolate(w, t)[2]]])
                   for f, w in ((left, left_wp), (right, right_wp))]
        env.step(np.concatenate(command))
        target = right.mocap(*interpolate(right_wp, t)[:2])[:3]
        errors.append(np.linalg.norm(env.physics.named.data.xpos["vx300s_right/gripper_link"] - target))
    assert max(errors) < 0.01, max(errors)


def test_the_adapter_env_observes_in_the_pipeline_s_keys():
    env = AlohaTransferCubeEnv(cameras=("top",), height=48, width=64)
    try:
        obs, info = env.reset(seed=5)
        assert set(obs) == {image_key("top"), OBS_STATE}
        assert obs[image_key("top")].shape == (48, 64, 3) and obs[OBS_STATE].shape == (14,)
        # gym-aloha's layout rule: seed s puts the cube where its AlohaTransferCube-v0 does for reset(seed=s)
        np.testing.assert_allclose(info["object_positions"][0, :2], cube_pose(5)[:2], atol=1e-6)
        mask = info["masks"]["top"]
        assert (mask == 1).any() and (mask == ROBOT_INSTANCE).any() and set(np.unique(mask)) <= {0, 1, ROBOT_INSTANCE}
        assert info["plan"] and info["subtask_success"] == [False, False]
        with pytest.raises(ValueError, match=r"takes \(14,\) joints"):
            env.step(np.zeros(4))
        obs, reward, terminated, truncated, info = env.step(obs[OBS_STATE])
        assert reward == 0 and not terminated and not truncated
    finally:
        env.close()


def test_a_shift_recolours_the_scene_and_nothing_else():
    views, states = {}, {}
    for shift in ("clean", "all"):
        env = AlohaTransferCubeEnv(height=48, width=64, shift=shift)
        try:
            obs, info = env.reset(seed=2)
            views[shift], states[shift] = obs[image_key("top")].astype(int), obs[OBS_STATE]
            no_object = info["masks"]["top"] == 0
        finally:
            env.close()
    np.testing.assert_array_equal(states["clean"], states["all"])
    table = no_object & (views["clean"].sum(-1) > 30)  # not the black void around it
    assert np.abs(views["clean"] - views["all"])[table].mean() > 30  # the table and the light changed


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"cameras": ("wrist",)}, "cameras=\\('wrist',\\) is invalid"),
    ({"shift": "fog"}, "shift='fog' is not an aloha shift"),
    ({"height": 0}, "height=0 must be a positive integer"),
])
def test_the_adapter_refuses_bad_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        AlohaTransferCubeEnv(**kwargs)


@pytest.mark.slow
def test_the_pipeline_runs_on_the_aloha_world(train_cli, tmp_path):
    """collect (the expert, recorded as a LeRobotDataset) -> segment -> fit -> export -> evaluate in the adapter env,
    at debug sizes: the export reads the real camera only and the 14 joints, and evaluate rolls it out."""
    import json

    common = ["collect.world=aloha", "collect.task=transfer_cube", "collect.episodes=2", "env.cameras=[top]",
              "env.height=48", "env.width=64", f"workdir={tmp_path / 'run'}", "debug=true"]
    for stage in ("collect", "segment", "fit"):
        done = train_cli(f"stage={stage}", *common, cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-3000:]
    assert "localisation from the masks alone" in done.stdout + done.stderr
    # Without the labels, the gripper heuristic on both arms finds the hand-over: each arm's polarity from the data
    # (gym-aloha's start pose holds the fingers almost shut, then the demonstration opens them).
    done = train_cli("stage=segment", f"source={tmp_path / 'run' / 'collect'}", f"workdir={tmp_path / 'heuristic'}",
                     "segment.temporal=heuristic", "segment.gripper_dims=[13,6]",
                     "segment.arm_names=[right arm,left arm]", "segment.ee_dims=[7,8,9]", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "right arm: gripper: observation.state[13] is closed below" in done.stdout
    episodes = [json.loads(line) for line in (tmp_path / "heuristic" / "segment" / "segments.jsonl").open()]
    for episode in episodes:
        assert [s["instruction"] for s in episode["subtasks"]] == [
            "grasp the red cube with the right arm", "grasp the red cube with the left arm",
            "place the red cube with the right arm"]
    done = train_cli("stage=export", *common, f"export.checkpoints_dir={tmp_path / 'checkpoints'}", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    config = json.loads((tmp_path / "run" / "export" / "config.json").read_text())
    assert config["config"]["cameras"] == ["top"] and config["config"]["action_dim"] == 14
    assert config["data"]["action_space"] == "absolute"
    done = train_cli("stage=evaluate", *common, f"checkpoint={tmp_path / 'run' / 'export'}",
                     "eval.env_id=data.aloha.env:objmask/AlohaTransferCube-v0", "eval.env_kwargs.shift=table",
                     "eval.episodes=1", "eval.workers=1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    metrics = json.loads((tmp_path / "run" / "evaluate" / "metrics.json").read_text())
    assert metrics["eval"]["env_kwargs"] == {"shift": "table"}
    (result,) = metrics["presets"].values()
    assert result["episodes"] == 1


@pytest.mark.slow
def test_the_readme_s_transfer_cube_cells_run_end_to_end(train_cli, tmp_path):
    """The README's one-command path (`+experiment=aloha_transfer_cube`, then aloha_shift) and its LeRobot baseline
    (drop the masks with lerobot-edit-dataset, lerobot-train, `+experiment=aloha_lerobot_act`) at debug sizes, into
    one results file with a cell per policy and shift."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    results = tmp_path / "results"
    common = ["debug=true", f"workdir={tmp_path / 'run'}", f"results.dir={results}", "eval.workers=1", "eval.videos=0",
              "collect.contact_sheet=false", "env.height=48", "env.width=64"]
    for command in (["+experiment=aloha_transfer_cube"], ["+experiment=aloha_shift", "eval.env_kwargs.shift=all"]):
        done = train_cli(*command, *common, cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-3000:]
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    no_masks = tmp_path / "run" / "collect_no_masks"
    edit = [bin_dir / "lerobot-edit-dataset", "--repo_id", "local/tabletop", "--root", tmp_path / "run" / "collect",
            "--new_repo_id", "local/aloha", "--new_root", no_masks, "--operation.type", "remove_feature",
            "--operation.feature_names", "['ground_truth.masks.top']"]
    subprocess.run(edit, check=True, env=env, capture_output=True)
    features = json.loads((no_masks / "meta" / "info.json").read_text())["features"]
    assert "ground_truth.masks.top" not in features and "observation.images.top" in features
    # LeRobot's ACT at a tiny size (the README trains its defaults), two steps, saved the way the README evaluates it.
    out = tmp_path / "run" / "lerobot_act"
    subprocess.run([bin_dir / "lerobot-train", "--dataset.repo_id=local/aloha", f"--dataset.root={no_masks}",
                    "--policy.type=act", "--policy.device=cpu", "--policy.pretrained_backbone_weights=null",
                    "--policy.push_to_hub=false", "--policy.dim_model=32", "--policy.n_heads=2",
                    "--policy.dim_feedforward=64", "--policy.chunk_size=10", "--policy.n_action_steps=10",
                    "--policy.vision_backbone=resnet18", "--num_workers=0", "--wandb.enable=false", "--steps=2",
                    "--batch_size=2", "--save_freq=2", f"--output_dir={out}"], check=True, env=env, capture_output=True)
    for shift in ("clean", "all"):
        done = train_cli("+experiment=aloha_lerobot_act", *common, f"eval.env_kwargs.shift={shift}",
                         f"checkpoint={out / 'checkpoints' / 'last' / 'pretrained_model'}", cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-3000:]
    cells = json.loads((results / "aloha.json").read_text())["cells"]
    labels = sorted((c["labels"]["policy"], c["labels"]["shift"]) for c in cells)
    assert labels == [("LeRobot ACT", "all"), ("LeRobot ACT", "clean"), ("focus ACT", "all"), ("focus ACT", "clean")]
    assert all(c["debug"] and c["eval"]["episodes"] == 1 for c in cells)
    assert {c["policy"] for c in cells} == {"act", "lerobot:act"}
