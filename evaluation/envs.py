"""The envs evaluation rolls out in (the tabletop under a shift preset, or any gymnasium id), their seeds, and
what a rollout reads from them (plan, privileged object positions, control rate, a camera frame)."""

from __future__ import annotations

from typing import Any

import numpy as np

from data.keys import image_key
from evaluation.config import EvalConfig


def episode_env_seed(seed: int, index: int) -> int:
    """The env seed of episode `index`: collect's rule (`data.collect.demonstrations.episode_seed`) on an index >=
    seed_offset."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def make_eval_env(cfg: EvalConfig, env_cfg, preset: str, policy_config: dict[str, Any]):
    """The tabletop under `preset` with the policy's cameras and image size, or `gymnasium.make(cfg.env_id)` (with
    the policy's cameras and image size where its constructor takes them, and `eval.env_kwargs`)."""
    if cfg.env_id:
        import gymnasium

        kwargs = {"max_episode_steps": cfg.max_steps} if cfg.max_steps else {}
        kwargs |= policy_view_kwargs(cfg.env_id, policy_config)
        return gymnasium.make(cfg.env_id, **(kwargs | dict(cfg.env_kwargs)))
    from data.sim import TabletopEnv

    height, width = policy_config.get("image_size") or (env_cfg.height, env_cfg.width)
    return TabletopEnv(
        task=cfg.task,
        n_distractors=env_cfg.n_distractors,
        shift=preset,
        height=int(height),
        width=int(width),
        cameras=tuple(policy_config.get("cameras") or env_cfg.cameras),
        render_masks=bool(cfg.localisation),  # the diagnostic's truth; the policy never sees it
        max_steps=cfg.max_steps,
        control_hz=env_cfg.control_hz,
    )


def policy_view_kwargs(env_id: str, policy_config: dict[str, Any]) -> dict[str, Any]:
    """`cameras`, `height`, `width` from the policy's config, for those of them env_id's constructor takes: an env
    that renders what it is asked for (the aloha adapter) then renders exactly what the policy reads."""
    import importlib
    import inspect

    import gymnasium
    from gymnasium.envs.registration import load_env_creator

    module, _, name = env_id.rpartition(":")
    if module:
        importlib.import_module(module)
    entry = gymnasium.spec(name).entry_point
    creator = load_env_creator(entry) if isinstance(entry, str) else entry
    try:
        accepted = set(inspect.signature(creator).parameters)
    except (TypeError, ValueError):  # a builtin or C entry point: no signature to read
        return {}
    height, width = policy_config.get("image_size") or (None, None)
    offered = {"cameras": tuple(policy_config.get("cameras") or ()), "height": height, "width": width}
    return {k: v for k, v in offered.items() if k in accepted and v}


def env_budget(env, cfg: EvalConfig) -> int:
    if cfg.max_steps:
        return int(cfg.max_steps)
    budget = getattr(env.unwrapped, "max_steps", None) or getattr(env.spec, "max_episode_steps", None)
    if not budget:
        raise ValueError(f"env {cfg.env_id or cfg.task} has no step budget; set eval.max_steps")
    return int(budget)


def subtask_plan(env, info: dict) -> tuple[list[str], list[str]]:
    """(instructions, kinds) of the episode's sub-tasks: the tabletop's task_spec, else info["plan"] /
    info["instruction"] of another env, else one unnamed sub-task."""
    spec = getattr(env.unwrapped, "task_spec", None)
    if spec is not None:
        return [s.instruction for s in spec.subtasks], [s.kind for s in spec.subtasks]
    plan = info.get("plan") or ([info["instruction"]] if info.get("instruction") else [""])
    return list(plan), ["subtask"] * len(plan)


def plan_objects(env) -> list[tuple[int, int]]:
    """(target id, related id) of every sub-task of the tabletop's episode, for a privileged (oracle) policy."""
    spec = getattr(env.unwrapped, "task_spec", None)
    if spec is None:
        raise ValueError(f"the oracle policy needs the tabletop's task spec; env {env} has none")
    return [tuple(int(i) for i in s.objects) for s in spec.subtasks]


def with_object_positions(obs: dict, info: dict, offsets: np.ndarray | None = None) -> dict:
    """obs + ground_truth.object_positions (the env's info: row i = instance id i + 1), each row moved by its row
    of `offsets` (N, 3) m where given (eval.oracle_offset_m)."""
    from data.keys import GT_OBJECT_POSITIONS

    if "object_positions" not in info:
        raise ValueError("the oracle policy needs info['object_positions'] (the tabletop's privileged state)")
    positions = np.asarray(info["object_positions"], dtype=np.float32)
    if offsets is not None:
        positions = positions + offsets[: len(positions)].astype(np.float32)
    return {**obs, GT_OBJECT_POSITIONS: positions}


def oracle_offsets(seed: int, n_objects: int, metres: float) -> np.ndarray | None:
    """(n_objects, 3): `metres` in a random horizontal direction per object, from the episode's seed; None at 0."""
    if metres <= 0:
        return None
    # Its own stream ([seed, 25]: the number), so the episode's env draws stay the same at every offset.
    angle = np.random.default_rng([seed, 25]).uniform(0, 2 * np.pi, n_objects)
    return np.stack([np.cos(angle), np.sin(angle), np.zeros(n_objects)], axis=1) * metres


def end_effector_dims(env) -> tuple[int, ...] | None:
    """The dims of observation.state holding the end effector's position in metres, and of the action holding its
    target, as the env declares them (metadata["end_effector_xyz"]; the tabletop does). None: the env does not say
    (e.g. gym-aloha's joint-space arms), and the jumps and jerk, which would read joint angles as metres, are not
    measured."""
    dims = env.unwrapped.metadata.get("end_effector_xyz")
    return tuple(int(d) for d in dims) if dims is not None else None


def gripper_command_dim(env) -> int | None:
    """The action dim of the gripper command (0 open .. 1 closed), as the env declares it (metadata["gripper_command"];
    the tabletop does); None where it does not (gym-aloha: one per arm), and closes are not counted."""
    dim = env.unwrapped.metadata.get("gripper_command")
    return int(dim) if dim is not None else None


def env_fps(env, default: float) -> float:
    """Control rate (Hz): the tabletop's `fps`, else the env's metadata["render_fps"], else `default`."""
    unwrapped = env.unwrapped
    return float(getattr(unwrapped, "fps", None) or unwrapped.metadata.get("render_fps") or default)


def camera_frame(env, obs: dict) -> np.ndarray:
    """Top-camera RGB for the video: from the observation when the policy sees it, else rendered."""
    key = image_key("top")
    if key in obs:
        return np.asarray(obs[key])
    if hasattr(env.unwrapped, "render_camera"):
        return env.unwrapped.render_camera("top")[0]
    images = [k for k in sorted(obs) if k.startswith("observation.images.")]
    if not images:
        raise ValueError(f"no camera image to record a video from; observation keys {sorted(obs)}")
    return np.asarray(obs[images[0]])
