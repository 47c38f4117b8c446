"""One evaluation episode: `rollout` steps the env with the policy and returns its EpisodeResult (episode.py)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from data.keys import OBS_STATE
from evaluation.envs import (
    camera_frame,
    end_effector_dims,
    env_fps,
    gripper_command_dim,
    oracle_offsets,
    plan_objects,
    subtask_plan,
    with_object_positions,
)
from evaluation.episode import EpisodeResult
from evaluation.localisation import localisation_record


def rollout(
    env,
    policy,
    seed: int,
    budget: int,
    preset: str = "",
    episode: int = 0,
    video: bool = False,
    stop_when_done: bool = True,
    default_fps: float = 10.0,
    probe=None,
    oracle_offset_m: float = 0.0,
) -> EpisodeResult:
    """One episode: reset(seed), reset(plan), step until the env reports success AND the wrapper finished its
    plan, or the env truncates, or `budget` steps (`stop_when_done=False`: only the last two).
    probe: an evaluation.localisation.FocusProbe on `policy` (its env renders masks): every policy call is checked
    against the true masks and positions (EpisodeResult.localisation). oracle_offset_m: the oracle rung reads every
    object position that far off (evaluation.envs.oracle_offsets); refused for a policy that reads pixels.

    A policy that samples (π's flow noise) draws from torch's global generator: it is seeded from the episode's seed
    for the episode, so an episode plays the same whichever worker runs it and whatever ran before it (π's table 0
    cell read 35/50 on `clean` with two workers and 38/50 with one before this), and the caller's generator is
    restored afterwards (training's rollouts must not replay one random stream after every rollout)."""
    devices = list(range(torch.cuda.device_count())) if torch.cuda.is_available() else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        return _rollout(env, policy, seed, budget, preset, episode, video, stop_when_done, default_fps, probe,
                        oracle_offset_m)  # fmt: skip


def _rollout(env, policy, seed, budget, preset, episode, video, stop_when_done, default_fps, probe, oracle_offset_m):
    obs, info = env.reset(seed=seed)
    plan, kinds = subtask_plan(env, info)
    # The oracle rung reads the true positions of the sub-task's objects (simulator state, tabletop only).
    privileged = bool(getattr(policy, "privileged", False))
    if privileged:
        policy.reset(plan=plan, plan_objects=plan_objects(env))
    else:
        if oracle_offset_m > 0:
            raise ValueError(
                f"eval.oracle_offset_m={oracle_offset_m} moves the oracle rung's positions; this policy "
                "reads pixels, not positions"
            )
        policy.reset(plan=plan)
    offsets = oracle_offsets(seed, len(info.get("object_positions", [])), oracle_offset_m) if privileged else None
    fps = env_fps(env, default_fps)
    ee_dims = end_effector_dims(env)
    pose = list(ee_dims or (0, 1, 2))  # the localisation probe's camera placement reads the tabletop's (0, 1, 2)
    ee = [np.asarray(obs[OBS_STATE], dtype=np.float64)[pose]]
    actions, replanned, subtask, success, latency, forward = [], [], [], [], [], []
    switches: dict[str, int] = {}
    frames: list[tuple[np.ndarray, list[str], bool]] | None = [] if video else None
    first_success = None
    subtask_success = [False] * len(plan)
    located: list[dict[str, Any]] | None = [] if probe is not None else None
    objects = plan_objects(env) if probe is not None else []
    false_switches = 0
    for t in range(budget):
        leaving = policy.subtask_index
        achieved = list(info.get("subtask_success", []))  # latched: reached at some earlier step
        started = time.perf_counter()
        action = policy(with_object_positions(obs, info, offsets) if privileged else obs)
        latency.append(time.perf_counter() - started)
        last = policy.last_info
        index = int(last.get("subtask_index", policy.subtask_index))
        focus = probe.take() if probe is not None else None
        if focus is not None:
            ids = objects[min(index, len(objects) - 1)]
            kind = kinds[min(index, len(kinds) - 1)] if kinds else None
            located.append(
                {
                    **localisation_record(
                        focus, info["masks"], info["object_positions"], ids, probe.cameras, kind, ee=ee[-1]
                    ),
                    "t": t,
                }
            )
        if frames is not None:
            text = plan[min(index, len(plan) - 1)] or "(no instruction)"
            lines = [f"{preset} ep {episode} t={t}", text]
            frames.append((camera_frame(env, obs).copy(), lines, bool(first_success)))
        obs, _, terminated, truncated, info = env.step(action)
        ok = bool(info.get("success", terminated))
        actions.append(np.asarray(action, dtype=np.float64))
        replanned.append(bool(last.get("replanned", False)))
        subtask.append(index)
        success.append(ok)
        forward.append(float(last.get("policy_latency_s", 0.0)))
        if last.get("switched"):
            switches[last["switched"]] = switches.get(last["switched"], 0) + 1
            false_switches += int(leaving < len(achieved) and not achieved[leaving])
        ee.append(np.asarray(obs[OBS_STATE], dtype=np.float64)[pose])
        subtask_success = list(info.get("subtask_success", [ok]))
        if ok and first_success is None:
            first_success = t + 1
        if truncated or (stop_when_done and ok and policy.done):
            break
    if frames is not None:
        status = "SUCCESS" if first_success else "no success"
        frames.append((camera_frame(env, obs).copy(), [f"{preset} ep {episode}: {status}"], bool(first_success)))
    return EpisodeResult(
        preset=preset,
        episode=episode,
        seed=seed,
        plan=plan,
        kinds=kinds,
        fps=fps,
        success=first_success is not None,
        success_at_end=bool(success[-1]) if success else False,
        steps_to_success=first_success,
        subtask_success=[bool(s) for s in subtask_success],
        plan_done=bool(policy.done),
        switches=switches,
        false_switches=false_switches,
        ee=np.stack(ee) if ee_dims is not None else None,
        ee_dims=ee_dims,
        gripper_dim=gripper_command_dim(env),
        actions=np.stack(actions) if actions else np.zeros((0, 4)),
        replanned=np.array(replanned, bool),
        subtask=np.array(subtask, np.int64),
        success_steps=np.array(success, bool),
        latency=np.array(latency),
        forward_latency=np.array(forward),
        frames=frames,
        localisation=located,
    )


def save_rollouts(results: list[EpisodeResult], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {}
    for r in results:
        for name in ("ee", "actions", "replanned", "subtask", "success_steps", "latency", "forward_latency"):
            arrays[f"ep{r.episode:03d}/{name}"] = getattr(r, name)
    np.savez_compressed(path, **arrays)
