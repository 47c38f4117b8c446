"""Collection speed on this machine: physics, rendering, env.step, and end-to-end `collect`.

    .venv/bin/python scripts/bench_collect.py [--task pick_place] [--episodes 8] [--steps 300]

End-to-end collection runs with workers=0 (simulation in the writing process), 1 and 2 in the same
command and prints each one's ratio to workers=0; then workers=1 with lerobot's own per-episode statistics and
embedding pass (`data.collect.writer.LEAN_EPISODE_WRITES` off), the competitor of our writer's shortcuts.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()  # MuJoCo reads MUJOCO_GL once, when first imported: choose it before that

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import data.collect.writer  # noqa: E402
from data.collect.demonstrations import (  # noqa: E402
    CollectConfig,  # noqa: E402
    collect_demonstrations,
    make_env,
)
from data.sim import ScriptedExpert  # noqa: E402
from data.sim.config import EnvConfig  # noqa: E402


def _expert_actions(env, steps: int, seed: int) -> list[np.ndarray]:
    env.reset(seed=seed)
    expert = ScriptedExpert(env, rng=np.random.default_rng(seed))
    expert.reset()
    actions = []
    for _ in range(steps):
        action, _, done = expert.act()
        if done:
            env.reset(seed=seed + len(actions))
            expert.reset()
            continue
        actions.append(action)
        env.step(action)
    return actions


def bench_env(env_cfg: EnvConfig, task: str, steps: int) -> dict[str, float]:
    env = make_env(env_cfg, task, "clean")
    try:
        actions = _expert_actions(env, steps, seed=0)
        # env.step: physics + both cameras' RGB and masks + success checks.
        env.reset(seed=0)
        start = time.perf_counter()
        for action in actions:
            env.step(action)
        step_s = (time.perf_counter() - start) / len(actions)
        # Physics alone: the same number of mj_step calls per control step, no rendering.
        env.reset(seed=0)
        start = time.perf_counter()
        for _ in actions:
            for _ in range(env.n_substeps):
                mujoco.mj_step(env.model, env.data)
        physics_s = (time.perf_counter() - start) / len(actions)
        # Rendering alone: RGB + instance mask of every camera, one frame's worth per iteration.
        start = time.perf_counter()
        for _ in range(len(actions)):
            for cam in env_cfg.cameras:
                env.render_camera(cam)
        render_s = (time.perf_counter() - start) / len(actions)
    finally:
        env.close()
    return {"env_step_fps": 1 / step_s, "physics_fps": 1 / physics_s, "render_fps": 1 / render_s}


def bench_collect(env_cfg: EnvConfig, task: str, episodes: int, workers: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cfg = CollectConfig(task=task, episodes=episodes, workers=workers, contact_sheet=False)
        summary = collect_demonstrations(Path(tmp) / "ds", cfg, env_cfg, seed=0)
    return summary.frames_per_second


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pick_place")
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    env_cfg = EnvConfig()

    env = bench_env(env_cfg, args.task, args.steps)
    results = {w: bench_collect(env_cfg, args.task, args.episodes, workers=w) for w in (0, 1, 2)}
    data.collect.writer.LEAN_EPISODE_WRITES = False
    lerobot_writes = bench_collect(env_cfg, args.task, args.episodes, workers=1)
    data.collect.writer.LEAN_EPISODE_WRITES = True
    print()
    print(
        f"machine: {os.cpu_count()} CPUs, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, "
        f"{env_cfg.height}x{env_cfg.width}, cameras={env_cfg.cameras}, task={args.task}"
    )
    print(f"physics only (mj_step x n_substeps) : {env['physics_fps']:8.1f} control steps/s")
    print(f"render only (RGB + mask, all cams)  : {env['render_fps']:8.1f} frames/s")
    print(f"env.step (physics + render + checks): {env['env_step_fps']:8.1f} steps/s")
    for workers, fps in results.items():
        print(f"collect end to end, workers={workers}       : {fps:8.1f} frames/s  ({fps / results[0]:.2f}x workers=0)")
    print(
        f"collect, workers=1, lerobot's writes : {lerobot_writes:8.1f} frames/s  "
        f"(ours {results[1] / lerobot_writes:.2f}x)"
    )


if __name__ == "__main__":
    main()
