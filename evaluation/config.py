"""`eval.*`: what stage=evaluate rolls out and how (EvalConfig), its checks, and the debug preset."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from data.errors import ConfigError
from data.sim.limits import SHIFT_PRESETS, TASK_FAMILIES

METRICS = "metrics.json"
TRAJECTORY_PNG = "trajectory_naive_vs_align.png"
LOCALISATION_LOG = "localisation.jsonl"  # eval.localisation: every policy call checked against the truth


@dataclass
class EvalConfig:
    episodes: int = 8  # per preset (the main job; issue 7's tables use >= 50)
    presets: list[str] = field(default_factory=lambda: list(SHIFT_PRESETS))
    task: str = "pick_place"
    # naive | ensemble | align | shift (InferencePolicy). ensemble: the README's execution table (issue 26) - on the
    # main job's export 40/50 clean like naive and align at offset 0, with a third of their jerk; align's offsets > 0
    # skip real motion in our synchronous evaluation (offset 2: 38/50, 2.4x naive's boundary jump).
    execution: str = "ensemble"
    offset: int = 2  # align / shift: resume at i* + offset (paper 002 Table 3)
    # align / shift: look for i* in the chunk's first `align_window` steps only (None = the whole chunk, paper 002's
    # rule). A grasp chunk descends, closes and lifts back to where it began; searched whole, its nearest point is
    # the end and execution skips the grasp (measured on one checkpoint, 30 clean episodes: whole chunk 16/30,
    # window 5 22/30, window 3 21/30, naive 22/30).
    align_window: int | None = 5
    switching: str = "mask"  # mask | fixed
    # Any other InferencePolicy keyword (completion_n, completion_threshold, steps_per_subtask,
    # max_steps_per_subtask, n_action_steps, ensemble_m, ...).
    policy_opts: dict[str, Any] = field(default_factory=dict)
    workers: int = 2  # rollout processes; <= 1 runs in this process
    videos: int = 1  # episodes per preset written to videos/<preset>.mp4
    max_steps: int | None = None  # per episode; None = the env's own budget
    # A gymnasium id (`gymnasium.make(env_id)`, "module:Env-v0" imports the module first) whose observations have
    # the dataset's keys, instead of the tabletop. `presets` are then ignored: one group named after the id.
    env_id: str | None = None
    # Keyword arguments of gymnasium.make(env_id) besides those evaluate fills in itself (the policy's `cameras`,
    # `height` and `width`, where the env's constructor takes them), e.g. the aloha adapter's `shift`.
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seed_offset: int = 10_000  # see the module docstring
    trajectory_steps: int = 40  # length of the naive-vs-align rollout of the trajectory plot (0 = no plot)
    # Diagnostic (evaluation/localisation.py): at every policy call, the focus backbone's keypoints and 3-D estimate
    # against the simulator's true masks and positions (rendered for the measurement only, never a policy input).
    localisation: bool = False
    # Diagnostic for the oracle rung only (issue 25: how precise must perception be?): every object position the
    # oracle reads is moved by this many metres in a random horizontal direction, drawn once per object and episode
    # from the episode's seed (a constant error, like a perception bias under a shift). 0 = the true positions.
    oracle_offset_m: float = 0.0
    # π exports only (issue 28: how many Euler steps does the flow head need?): integrate the action chunk in this
    # many steps instead of the export's own `flow.num_steps`. None = the export's.
    flow_steps: int | None = None


def validate_eval(cfg: EvalConfig) -> None:
    from models.inference import EXECUTIONS, SWITCHINGS  # torch: only when validating

    if cfg.episodes < 1:
        raise ConfigError(f"eval.episodes={cfg.episodes} must be at least 1")
    if cfg.env_kwargs and not cfg.env_id:
        raise ConfigError(f"eval.env_kwargs={dict(cfg.env_kwargs)} needs eval.env_id (they are gymnasium.make's)")
    if cfg.localisation and cfg.env_id:
        # It reads each sub-task's object ids from the tabletop's task spec, which another env does not have.
        raise ConfigError(
            f"eval.localisation=true measures the tabletop's objects and eval.env_id={cfg.env_id!r} is another env; "
            "allowed: eval.localisation=false there"
        )
    if cfg.env_id is None:
        bad = [p for p in cfg.presets if p not in SHIFT_PRESETS]
        if bad or not cfg.presets:
            raise ConfigError(
                f"eval.presets={list(cfg.presets)} is not valid; allowed: a non-empty list of "
                f"{', '.join(SHIFT_PRESETS)}"
            )
        if len(set(cfg.presets)) != len(cfg.presets):
            raise ConfigError(f"eval.presets={list(cfg.presets)} has duplicates")
        if cfg.task not in TASK_FAMILIES:
            raise ConfigError(f"eval.task='{cfg.task}' is not a task family; allowed: {', '.join(TASK_FAMILIES)}")
    if cfg.execution not in EXECUTIONS:
        raise ConfigError(f"eval.execution='{cfg.execution}' is not valid; allowed: {', '.join(EXECUTIONS)}")
    if cfg.switching not in SWITCHINGS:
        raise ConfigError(f"eval.switching='{cfg.switching}' is not valid; allowed: {', '.join(SWITCHINGS)}")
    for name in ("offset", "workers", "videos", "seed_offset", "trajectory_steps"):
        if getattr(cfg, name) < 0:
            raise ConfigError(f"eval.{name}={getattr(cfg, name)} must be >= 0")
    if cfg.oracle_offset_m < 0:
        raise ConfigError(f"eval.oracle_offset_m={cfg.oracle_offset_m} must be >= 0 (metres)")
    if cfg.max_steps is not None and cfg.max_steps < 1:
        raise ConfigError(f"eval.max_steps={cfg.max_steps} must be None or >= 1")
    if cfg.flow_steps is not None and (isinstance(cfg.flow_steps, bool) or cfg.flow_steps < 1):
        raise ConfigError(f"eval.flow_steps={cfg.flow_steps} must be None (the export's own) or an integer >= 1")
    if cfg.align_window is not None and cfg.align_window < 1:
        raise ConfigError(f"eval.align_window={cfg.align_window} must be None or >= 1")
    clash = {"execution", "offset", "align_window", "switching", "device"} & set(cfg.policy_opts)
    if clash:
        raise ConfigError(f"eval.policy_opts sets {sorted(clash)}; use eval.<name> instead")


def debug_eval(cfg: EvalConfig) -> EvalConfig:
    """`debug=true`: one short episode on at most two presets, so evaluate finishes in seconds."""
    return dataclasses.replace(
        cfg,
        episodes=1,
        presets=list(cfg.presets[:2]),
        max_steps=min(cfg.max_steps or 30, 30),
        videos=min(cfg.videos, 1),
        trajectory_steps=min(cfg.trajectory_steps, 20),
    )
