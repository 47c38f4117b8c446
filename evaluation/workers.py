"""Rollout processes: each holds one policy, one env per preset (built on first use) and one torch thread, and
runs one task (an episode, or the trajectory plot's pair of rollouts) at a time."""

from __future__ import annotations

from typing import Any

from data.errors import ConfigError
from evaluation.config import EvalConfig
from evaluation.envs import env_budget, make_eval_env
from evaluation.rollout import rollout

# Per rollout process: the policy, the envs (one per preset, built on first use) and the settings.
_WORKER: dict[str, Any] = {}


def init_worker(checkpoint: str, cfg: dict, env_cfg: dict, single_thread: bool) -> None:
    import torch

    from data.sim.config import EnvConfig
    from data.sim.gl import ensure_gl

    if single_thread:
        torch.set_num_threads(1)
    ensure_gl()
    _WORKER.clear()
    _WORKER.update(checkpoint=checkpoint, cfg=EvalConfig(**cfg), env_cfg=EnvConfig(**env_cfg), envs={})
    _WORKER["policy"] = load_policy(checkpoint, _WORKER["cfg"], _WORKER["cfg"].execution)
    _WORKER["probe"] = None
    if _WORKER["cfg"].localisation:
        from evaluation.localisation import FocusProbe

        _WORKER["probe"] = FocusProbe(_WORKER["policy"])


def load_policy(checkpoint: str, cfg: EvalConfig, execution: str):
    """Our export as an InferencePolicy, or a LeRobot `pretrained_model` folder as a LeRobotPolicy (its own
    execution: `eval.execution` and the switching settings are ours and do not apply)."""
    from evaluation.lerobot_policy import LeRobotPolicy, is_lerobot_folder
    from models.inference import InferencePolicy

    if is_lerobot_folder(checkpoint):
        _check_flow_steps(cfg, checkpoint, policy=None)
        return LeRobotPolicy(checkpoint)
    wrapper = InferencePolicy.from_pretrained(
        checkpoint,
        device="cpu",
        execution=execution,
        offset=cfg.offset,
        align_window=cfg.align_window,
        switching=cfg.switching,
        **cfg.policy_opts,
    )
    _check_flow_steps(cfg, checkpoint, policy=wrapper.meta.get("policy"))
    if cfg.flow_steps is not None:
        wrapper.policy.model.config.flow.num_steps = cfg.flow_steps  # what PiModel.sample integrates with
    return wrapper


def _check_flow_steps(cfg: EvalConfig, checkpoint: str, policy: str | None) -> None:
    """eval.flow_steps is a π export's setting: one line naming it and what `checkpoint` is for any other policy
    (policy: the export's policy name; None = a LeRobot folder)."""
    if cfg.flow_steps is not None and policy != "pi":
        kind = "a LeRobot policy" if policy is None else f"a {policy!r} export"
        raise ConfigError(
            f"eval.flow_steps={cfg.flow_steps} sets a π export's Euler steps and {checkpoint} is {kind}; "
            "allowed there: eval.flow_steps=null"
        )


def _worker_env(preset: str):
    envs = _WORKER["envs"]
    if preset not in envs:
        envs[preset] = make_eval_env(_WORKER["cfg"], _WORKER["env_cfg"], preset, _WORKER["policy"].meta["config"])
    return envs[preset]


def run_task(task: tuple) -> Any:
    kind, preset, episode, seed, video = task
    cfg: EvalConfig = _WORKER["cfg"]
    env = _worker_env(preset)
    fps = _WORKER["env_cfg"].control_hz
    try:
        if kind == "episode":
            return rollout(env, _WORKER["policy"], seed, env_budget(env, cfg), preset, episode, video, default_fps=fps,
                           probe=_WORKER["probe"], oracle_offset_m=cfg.oracle_offset_m)
        # The trajectory plot: the same seed under naive and align, a fixed number of steps (no early stop).
        steps = min(cfg.trajectory_steps, env_budget(env, cfg))
        out = {}
        for execution in ("naive", "align"):
            policy = load_policy(_WORKER["checkpoint"], cfg, execution)
            out[execution] = rollout(env, policy, seed, steps, preset, episode, stop_when_done=False, default_fps=fps)
        return out
    except Exception as err:
        raise RuntimeError(
            f"{kind} of preset '{preset}', episode {episode} (env seed {seed}): {type(err).__name__}: {err}"
        ) from err


def close_worker_envs() -> None:
    for env in _WORKER.get("envs", {}).values():
        env.close()
    _WORKER.clear()
