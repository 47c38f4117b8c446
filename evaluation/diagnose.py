"""Does a policy know where to go on a layout it never saw? Its first chunk against the expert's first steps.

    first_chunk_check(checkpoint, collect_dir, fit_dir, ...) -> {split: stats}

For every layout of three splits, the env is reset to that layout, the exported policy predicts its first chunk
(k actions) from the first observation under the first sub-task's instruction, and the noiseless scripted expert
then acts k steps from the same state. Per split: the median xy distance between the two over the chunk and at its
last step, and the mean cosine between their headings (chunk end minus start position, in xy; 1 = the policy sets
off the expert's way, 0 = no relation).

Splits: `training` and `held-out` are the collected episodes the fit trained on and held out (their env seeds from
collect's `meta/tabletop/episodes.jsonl`, the split from the fit's summary), `evaluation` the layouts
`evaluate_policy` draws. A policy that is close on `training` and far on `held-out` / `evaluation` has memorised
its layouts instead of learning to find the object. Only the first chunk is compared: after it the two would act
from different states.
"""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from data.collect.demonstrations import SIDECAR
from data.sim.config import EnvConfig
from evaluation.config import EvalConfig
from evaluation.envs import episode_env_seed


def _stats(errors: list[np.ndarray], cosines: list[float]) -> dict[str, Any]:
    return {
        "layouts": len(errors),
        "xy_error_mean_m": float(np.median([e.mean() for e in errors])),
        "xy_error_end_m": float(np.median([e[-1] for e in errors])),
        "heading_cos": float(np.mean(cosines)),
    }


def compare_first_chunk(env, policy, env_seed: int) -> tuple[np.ndarray, float]:
    """(per-step xy distance policy vs expert over the first chunk, heading cosine) on one layout."""
    from data.sim.expert import ScriptedExpert

    obs, _ = env.reset(seed=env_seed)
    policy.reset(plan=[s.instruction for s in env.task_spec.subtasks])
    chunk, _ = policy.predict_chunk(obs)
    expert = ScriptedExpert(env, rng=np.random.default_rng(0), noise=0.0)
    expert.reset()
    start = env.ee_position()[:2]
    reference = []
    for _ in range(len(chunk)):
        action, _, _ = expert.act()
        reference.append(action)
        env.step(action)
    reference = np.asarray(reference)
    error = np.linalg.norm(chunk[:, :2] - reference[:, :2], axis=1)
    a, b = chunk[-1, :2] - start, reference[-1, :2] - start
    cosine = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-9))
    return error, cosine


def collected_env(collect_dir: Path) -> tuple[EnvConfig, str]:
    """(env settings, task family) the demonstrations in `collect_dir` were made with (its meta/tabletop/info.json).

    The layouts are replayed from their seeds, so the env must be the collection's: with another distractor count
    or image size a seed gives another scene, or observations the policy was not trained on.
    """
    path = Path(collect_dir) / SIDECAR / "info.json"
    if not path.is_file():
        raise ValueError(f"{path} does not exist: {collect_dir} is not a tabletop collect folder")
    info = json.loads(path.read_text())
    env = info["env"]
    return EnvConfig(**{f.name: env[f.name] for f in fields(EnvConfig) if f.name in env}), info["task_family"]


def layout_seeds(collect_dir: Path, fit_dir: Path, layouts: int, seed: int, seed_offset: int) -> dict[str, list[int]]:
    """Env seeds per split (see the module docstring), at most `layouts` each."""
    sidecar = Path(collect_dir) / SIDECAR / "episodes.jsonl"
    summary = Path(fit_dir) / "summary.json"
    for path, what in ((sidecar, "the collect stage's per-episode seeds"), (summary, "the fit's train/held-out split")):
        if not path.is_file():
            raise ValueError(f"{path} does not exist ({what}); pass the collect folder and the fit folder of one run")
    seeds = {e["episode_index"]: e["seed"] for e in map(json.loads, sidecar.read_text().splitlines())}
    split = json.loads(summary.read_text())
    return {
        # Training indices are those of the fit's dataset; with augmented copies only the originals are in collect.
        "training": [seeds[i] for i in split["train_episodes"] if i in seeds][:layouts],
        "held-out": [seeds[i] for i in split["val_episodes"] if i in seeds][:layouts],
        "evaluation": [episode_env_seed(seed, seed_offset + e) for e in range(layouts)],
    }


def first_chunk_check(
    checkpoint: Path,
    collect_dir: Path,
    fit_dir: Path,
    env_cfg: EnvConfig | None = None,
    task: str | None = None,
    layouts: int = 20,
    seed: int = 0,
    seed_offset: int = EvalConfig.seed_offset,  # evaluate_policy's layouts unless told otherwise
) -> dict[str, dict[str, Any]]:
    """{split: stats} for the exported policy at `checkpoint`; see the module docstring.

    env_cfg, task: None = those of the collection (what the policy was trained on; see `collected_env`).
    """
    from data.collect.demonstrations import make_env
    from models.inference import InferencePolicy

    if layouts < 1:
        raise ValueError(f"layouts={layouts}: need at least 1")
    if env_cfg is None or task is None:
        collected, family = collected_env(collect_dir)
        env_cfg, task = env_cfg or collected, task or family
    policy = InferencePolicy.from_pretrained(checkpoint, execution="naive")
    env = make_env(env_cfg, task, "clean")
    try:
        out = {}
        for split, seeds in layout_seeds(collect_dir, fit_dir, layouts, seed, seed_offset).items():
            pairs = [compare_first_chunk(env, policy, s) for s in seeds]
            out[split] = _stats([e for e, _ in pairs], [c for _, c in pairs]) if pairs else {"layouts": 0}
        return out
    finally:
        env.close()


__all__ = ["collected_env", "compare_first_chunk", "first_chunk_check", "layout_seeds"]
