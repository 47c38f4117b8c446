"""`stage=collect` with `collect.world=aloha`: the scripted transfer-cube expert's demonstrations, a LeRobotDataset v3.

Each attempt plans in gym-aloha's mocap task (expert.py) and is replayed, joint targets step by step, in the adapter
env (env.py), which renders the cameras and the cube's segmentation; only replays that gym-aloha's reward calls a
success are kept (with `keep_failed`, all). The dataset is what a robot could have recorded, plus the masks:
`observation.images.<cam>`, `observation.state` / `action` (14 joints, gym-aloha's layout), the instruction as
`task`, the script's sub-task labels and MuJoCo's instance masks (`ground_truth.masks.<cam>`: 1 = the cube,
ROBOT_INSTANCE = the arms), and no object positions (a robot has none; the pipeline trains from masks alone). The
sidecar (meta/tabletop/, the tabletop's format) names the one object and the two sub-tasks.

The rollouts run in this process: with one renderer per process and 2 cores, the writer's video encoding beside it
is already the second core's work.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from data import keys
from data.collect.demonstrations import (
    SIDECAR,
    CollectConfig,
    CollectSummary,
    EpisodeRecord,
    attempts_needed,
    episode_seed,
    write_records,
)
from data.collect.writer import create_dataset, quiet_encoders
from data.sim.config import EnvConfig

ROBOT_TYPE = "aloha_bimanual_viperx"
CUBE = {"name": "red cube", "colour": "red", "shape": "cube", "size": 0.04, "role": "target", "instance_id": 1}


def features(env_cfg: EnvConfig) -> dict[str, dict]:
    from gym_aloha.constants import JOINTS

    h, w = env_cfg.height, env_cfg.width
    out: dict[str, dict] = {}
    for cam in env_cfg.cameras:
        out[keys.image_key(cam)] = {"dtype": "video", "shape": (h, w, 3), "names": ["height", "width", "channels"]}
    for cam in env_cfg.cameras:
        out[keys.mask_key(cam)] = {"dtype": "uint8", "shape": (h, w), "names": ["height", "width"]}
    out[keys.OBS_STATE] = {"dtype": "float32", "shape": (len(JOINTS),), "names": list(JOINTS)}
    out[keys.ACTION] = {"dtype": "float32", "shape": (len(JOINTS),), "names": list(JOINTS)}
    out[keys.SUBTASK_INDEX] = {"dtype": "int64", "shape": (1,), "names": None}
    out[keys.SUBTASK_OBJECTS] = {"dtype": "int64", "shape": (2,), "names": ["target", "related"]}
    return out


def record_episode(env, planner, attempt: int, seed: int, noise: float) -> EpisodeRecord:
    """Plan one attempt in `planner` (the mocap task, make_task_env(end_effector=True)), replay it in `env` (an
    AlohaTransferCubeEnv) and record every frame."""
    from data.aloha.env import CUBE_INSTANCE, INSTRUCTION, SUBTASKS
    from data.aloha.expert import LIFT_AT, expert_joint_trajectory
    from data.aloha.physics import cube_pose

    seq = episode_seed(seed, attempt)
    env_seed = int(seq.generate_state(1)[0]) % (2**31)  # gym-aloha's layout rule takes a RandomState seed
    started = time.perf_counter()
    actions, _ = expert_joint_trajectory(cube_pose(env_seed), np.random.default_rng(seq.spawn(1)[0]), noise,
                                         steps=env.max_steps, env=planner)
    obs, info = env.reset(seed=env_seed)
    rows: dict[str, list[np.ndarray]] = {}
    success = False
    for t, action in enumerate(actions):
        for cam in env.cameras:
            rows.setdefault(keys.image_key(cam), []).append(obs[keys.image_key(cam)])
            rows.setdefault(keys.mask_key(cam), []).append(info["masks"][cam])
        rows.setdefault(keys.OBS_STATE, []).append(obs[keys.OBS_STATE])
        rows.setdefault(keys.ACTION, []).append(action)
        rows.setdefault(keys.SUBTASK_INDEX, []).append(np.array([int(t >= LIFT_AT)], np.int64))
        rows.setdefault(keys.SUBTASK_OBJECTS, []).append(np.array([CUBE_INSTANCE, 0], np.int64))
        obs, _, _, truncated, info = env.step(action)
        success |= bool(info["success"])
        if truncated:
            break
    frames = {name: np.stack(values) for name, values in rows.items()}
    length = len(frames[keys.ACTION])
    bounds = [(0, min(LIFT_AT, length) - 1), (LIFT_AT, length - 1)]
    subtasks = [
        {"index": i, "kind": kind, "instruction": text, "objects": [CUBE_INSTANCE, 0],
         "start": start if start <= end else None, "end": end if start <= end else None}
        for i, ((kind, text), (start, end)) in enumerate(zip(SUBTASKS, bounds, strict=True))
    ]
    return EpisodeRecord(attempt=attempt, seed=env_seed, success=success, instruction=INSTRUCTION, frames=frames,
                         subtasks=subtasks, objects=[dict(CUBE)], subtask_success=list(info["subtask_success"]),
                         sim_seconds=time.perf_counter() - started)


def record_transfer_cube(out: Path, cfg: CollectConfig, env_cfg: EnvConfig, seed: int) -> CollectSummary:
    """Write `cfg.episodes` successful expert demonstrations to a new LeRobotDataset at `out`."""
    from data.aloha.env import AlohaTransferCubeEnv
    from data.aloha.physics import FPS, make_task_env

    out = Path(out)
    quiet_encoders()
    started = time.perf_counter()
    env = AlohaTransferCubeEnv(cameras=tuple(env_cfg.cameras), height=env_cfg.height, width=env_cfg.width,
                               shift=cfg.shift)
    try:
        dataset = create_dataset(repo_id=cfg.repo_id, fps=FPS, features=features(env_cfg), root=out,
                                 robot_type=ROBOT_TYPE)
        planner = make_task_env(end_effector=True)  # loaded once: every attempt resets it
        records = (record_episode(env, planner, attempt, seed, cfg.noise) for attempt in range(attempts_needed(cfg)))
        summary = write_records(out, dataset, records, cfg, FPS, "aloha transfer_cube", list(env_cfg.cameras),
                                started)
    finally:
        env.close()
    info = {"format": "tabletop-ground-truth/1", "world": "aloha", "task_family": "transfer_cube",
            "shift": cfg.shift, "seed": seed, "noise": cfg.noise, "env": {**vars(env_cfg), "control_hz": FPS},
            "max_objects": 1, "state": "gym-aloha qpos: 6 left arm joints, left gripper (0 closed .. 1 open), "
            "6 right arm joints, right gripper", "action": "absolute joint targets in the same layout"}
    (out / SIDECAR / "info.json").write_text(json.dumps(info, indent=2, default=list))
    return summary
