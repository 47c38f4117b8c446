"""`InferencePolicy`: one call from an exported checkpoint to a controller (raw numpy obs in, numpy action out).

    policy = InferencePolicy.from_pretrained("checkpoints/demo")  # execution="ensemble", the default
    policy.reset(plan=[st.instruction for st in env.task_spec.subtasks])
    obs, _ = env.reset(seed=0)
    while not policy.done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        ...

The wrapper owns batching (HWC uint8 → (1, 3, H, W) uint8 tensors, state → (1, S) float32; the checks and
conversions are in models/observation.py), the device, the instruction of the current sub-task (`task` =
plan[subtask_index]), how chunks are executed, and when a sub-task is over; normalisation lives inside the policy.
Execution modes (`execution=`):

- ``naive``: execute the first `n_action_steps` actions of each chunk, then predict the next one.
- ``ensemble`` (the default): predict every step and execute ACT's temporal ensemble of all chunks covering the step
  (`models.chunking.TemporalEnsembler`, weight exp(−m·i), i = 0 the oldest prediction). The README's execution
  table (issue 26): on the main job's export it ties the best success with a third of naive execution's jerk, for a
  policy call every step; align only pays where inference latency lets the robot move on during a call.
- ``align``: paper 002 §3.4. When the executing chunk has run out, predict the next chunk C, take
  i* = argmin_i ‖p − C[i]‖ over `align_dims` with p the CURRENT end-effector pose (observation.state dims
  `align_dims`; actions are absolute ee targets, so the same dims of the action are poses), and execute
  from i* + offset (clamped to the chunk's last step, see `models.chunking.aligned_start`) for at most
  `n_action_steps` steps and never past the chunk end. The first chunk after `reset()` has no predecessor to be
  continuous with and runs from index 0; the first chunk of a later sub-task is aligned like any other.
- ``shift``: like align, but the chunk is first translated so that C[i*] lands exactly on p (only the pose
  dims move, the gripper does not), removing the residual jump ‖p − C[i*]‖ that align leaves.

Sub-task switching (`switching=`): ``mask`` is paper 003's task-completion checker — the sub-task is complete once
`completion_n` consecutive executed actions have invalid-probability (1 − valid_prob of the executed step; in
ensemble mode the ensembled valid_prob) strictly above `completion_threshold`; ``fixed`` switches after
`steps_per_subtask` steps (an int for all sub-tasks or one per sub-task) for the ablation. In both,
`max_steps_per_subtask` is a fallback budget. On a switch the chunk queue / ensembler and the checker are reset
and the next call uses the next instruction; after the last sub-task `done` is True and `subtask_index` equals
len(plan) (it always counts the sub-tasks completed so far). Once done, calls hold the last action without
running the policy.

Bad input raises ValueError naming the key, what was expected and what came. A non-finite observation.state:
``on_nan="raise"`` raises; ``on_nan="hold"`` returns the last action returned (the last safe one) and drops the
executing chunk so that the next good observation re-plans from fresh (the ensembler just advances a step); the
held step counts towards the step budgets but is not seen by the completion checker (no policy output was
executed). A NaN on the first step, with no action to hold, raises in both modes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch

from data.keys import OBS_STATE
from models.base import Policy
from models.chunking import CompletionChecker, TemporalEnsembler, align_index, aligned_start, shift_chunk
from models.observation import check_observation, chunk_arrays, observation_batch, privileged_inputs

EXECUTIONS = ("naive", "ensemble", "align", "shift")
# Modes that compare the end effector in the state with the actions' first dims: they need absolute targets.
STATE_ALIGNED = ("align", "shift")


def check_execution_fits(execution: str, meta: dict[str, Any], where: str) -> None:
    """ValueError naming `where` (the setting) when `execution` compares the state with actions the export says are
    deltas (meta["data"]["action_space"], recorded by fit; an export without it is not checked)."""
    space = (meta.get("data") or {}).get("action_space")
    if execution in STATE_ALIGNED and space == "delta":
        raise ValueError(
            f"{where}: {execution} compares the end-effector pose in the state with the actions, and this policy's "
            f"actions are deltas (detected from its training data); allowed: naive, ensemble"
        )


SWITCHINGS = ("mask", "fixed")
ON_NAN = ("raise", "hold")
# What the controller does once the plan is done: "hold" the last action (stay where the robot is rather than act on
# no instruction), or "continue" with the last sub-task's policy, for a world whose last sub-task ends only when the
# env says so: a completion that fires early (issue 27's bimanual handover) then costs a few steps, not the episode.
AFTER_PLAN = ("hold", "continue")


class InferencePolicy:
    """Closed-loop controller around a `Policy`. See the module docstring for the execution and switching rules.

    Attributes after each call: `subtask_index` (sub-tasks completed so far = index of the current one; with
    after_plan="continue" it stays on the last), `done`, `instruction` (None once done, unless
    after_plan="continue"), `n_predictions` (policy calls since reset) and `last_info`: {"valid_prob": float,
    "replanned": bool, "chunk_index": int | None (None in ensemble mode / when held), "i_star": int | None, "start":
    int | None (set on an aligned re-plan), "subtask_index": int (of the action returned), "switched": None | "mask"
    | "fixed" | "budget", "held": bool, "done": bool, "step": int,
    "latency_s": float (the whole call), "policy_latency_s": float (predict_action_chunk only, 0 if not run)}.
    """

    @classmethod
    def from_pretrained(
        cls,
        path: Any,
        device: str | torch.device = "cpu",
        execution: str = "ensemble",
        merge_adapters: bool = True,
        **opts: Any,
    ) -> InferencePolicy:
        """Load an export folder with `models.export.load_exported(path, device) -> (policy, meta)` and wrap it.

        merge_adapters: fold the export's DoRA adapters into their base weights (the same function, without peft
        recomputing every adapted weight's norm per call: `scripts/bench_inference.py --export` times both).
        Text encoders also remember each instruction's features (`models.common.text.cache_text_outputs`), so a
        sub-task's instruction is encoded once, not at every prediction.
        opts: the keyword arguments of `__init__`. The export's config.json record is kept as `self.meta`.
        """
        from models.common.adapters import merge_adapters as merge
        from models.common.text import cache_text_outputs
        from models.export import load_exported  # imported here: export pulls in the checkpoint code

        policy, meta = load_exported(path, device=device)
        check_execution_fits(execution, meta, where=f"execution={execution!r}")
        # The policy was loaded for this wrapper alone and is never trained again: its weights are fixed.
        if merge_adapters:
            merge(policy)
        cache_text_outputs(policy)
        wrapper = cls(policy, device=device, execution=execution, **opts)
        wrapper.meta = meta
        return wrapper

    def __init__(
        self,
        policy: Policy,
        device: str | torch.device = "cpu",
        execution: str = "ensemble",
        n_action_steps: int | None = None,
        offset: int = 2,
        align_dims: Sequence[int] = (0, 1, 2),
        align_window: int | None = None,
        ensemble_m: float = 0.01,
        completion_n: int = 3,
        completion_threshold: float = 0.75,
        switching: str = "mask",
        steps_per_subtask: int | Sequence[int] | None = None,
        max_steps_per_subtask: int | None = None,
        on_nan: str = "raise",
        after_plan: str = "hold",
    ):
        """policy: a `Policy` whose config has cameras, image_size (H, W), state_dim, action_dim, n_action_steps.

        n_action_steps: actions executed per chunk in naive/align/shift (default: the policy config's);
        offset: align/shift resume at i* + offset (paper 002 Table 3: 2 is best); align_dims: pose dims of both
        observation.state and action; align_window: search i* in the chunk's first `align_window` steps only
        (None = the whole chunk; see `models.chunking.align_index`); ensemble_m: temporal-ensembling coefficient;
        completion_n / completion_threshold: the checker; steps_per_subtask: for switching="fixed";
        max_steps_per_subtask: the fallback budget (None = none); on_nan: "raise" | "hold"; after_plan: "hold" |
        "continue" (AFTER_PLAN).
        """
        cfg = policy.config
        errors: list[str] = []

        def need(ok: bool, msg: str) -> None:
            if not ok:
                errors.append(msg)

        need(execution in EXECUTIONS, f"execution must be one of {EXECUTIONS}, got {execution!r}")
        need(switching in SWITCHINGS, f"switching must be one of {SWITCHINGS}, got {switching!r}")
        need(on_nan in ON_NAN, f"on_nan must be one of {ON_NAN}, got {on_nan!r}")
        need(after_plan in AFTER_PLAN, f"after_plan must be one of {AFTER_PLAN}, got {after_plan!r}")
        n_action_steps = cfg.n_action_steps if n_action_steps is None else n_action_steps
        chunk_size = getattr(cfg, "chunk_size", None)
        need(
            _is_pos_int(n_action_steps) and (chunk_size is None or n_action_steps <= chunk_size),
            f"n_action_steps must be an integer in [1, chunk_size={chunk_size}], got {n_action_steps!r}",
        )
        need(_is_int(offset) and offset >= 0, f"offset must be an integer >= 0, got {offset!r}")
        align_dims = tuple(align_dims)
        pose_dims = min(cfg.state_dim, cfg.action_dim)
        need(
            len(align_dims) >= 1
            and all(_is_int(d) and 0 <= d < pose_dims for d in align_dims)
            and len(set(align_dims)) == len(align_dims),
            f"align_dims must be distinct indices in [0, min(state_dim, action_dim)={pose_dims}), got {align_dims}",
        )
        need(
            align_window is None or _is_pos_int(align_window),
            f"align_window must be None or an integer >= 1, got {align_window!r}",
        )
        need(math.isfinite(ensemble_m), f"ensemble_m must be finite, got {ensemble_m!r}")
        need(_is_pos_int(completion_n), f"completion_n must be an integer >= 1, got {completion_n!r}")
        need(0.0 <= completion_threshold < 1.0, f"completion_threshold must be in [0, 1), got {completion_threshold!r}")
        if switching == "fixed":
            ok = _is_pos_int(steps_per_subtask) or (
                isinstance(steps_per_subtask, Sequence)
                and len(steps_per_subtask) > 0
                and all(_is_pos_int(s) for s in steps_per_subtask)
            )
            need(
                ok,
                f"switching='fixed' needs steps_per_subtask = an integer >= 1 or a list of them, "
                f"got {steps_per_subtask!r}",
            )
        else:
            # Silently ignoring it would make an ablation run the wrong rule.
            need(
                steps_per_subtask is None,
                f"steps_per_subtask={steps_per_subtask!r} is only used with "
                f"switching='fixed' (switching={switching!r})",
            )
        need(
            max_steps_per_subtask is None or _is_pos_int(max_steps_per_subtask),
            f"max_steps_per_subtask must be None or an integer >= 1, got {max_steps_per_subtask!r}",
        )
        if errors:
            raise ValueError("invalid InferencePolicy settings: " + "; ".join(errors))

        self.device = torch.device(device)
        self.policy = policy.to(self.device).eval()
        self.cameras = list(cfg.cameras)
        self.image_size = tuple(int(s) for s in cfg.image_size)  # (H, W)
        self.state_dim, self.action_dim = int(cfg.state_dim), int(cfg.action_dim)
        self.uses_text = bool(getattr(cfg, "use_text", True))
        # The oracle rung (vision.backbone="oracle") reads the true positions of the sub-task's objects: the
        # observation carries ground_truth.object_positions and reset() the plan's object ids.
        self.privileged = bool(getattr(cfg, "privileged", False))
        self.execution, self.switching, self.on_nan, self.after_plan = execution, switching, on_nan, after_plan
        self.n_action_steps, self.offset, self.align_dims = int(n_action_steps), int(offset), align_dims
        self.align_window = align_window
        self.steps_per_subtask = (
            list(steps_per_subtask) if isinstance(steps_per_subtask, Sequence) else steps_per_subtask
        )
        self.max_steps_per_subtask = max_steps_per_subtask
        self.meta: dict = {}
        self._ensembler = TemporalEnsembler(ensemble_m)
        self._checker = CompletionChecker(completion_n, completion_threshold)
        self.plan: list[str] | None = None
        # Ready to run as one instruction-free sub-task where that makes sense; otherwise __call__ waits for
        # reset(plan) (a text policy needs instructions, a per-sub-task step list needs its sub-tasks).
        per_subtask = isinstance(self.steps_per_subtask, list) and len(self.steps_per_subtask) > 1
        if not self.uses_text and not self.privileged and not per_subtask:
            self.reset()

    # ---- episode / plan ---------------------------------------------------------------------------------------

    def reset(
        self,
        plan: Sequence[str] | None = None,
        instruction: str | None = None,
        plan_objects: Sequence[Sequence[int]] | None = None,
    ) -> None:
        """Start an episode. plan: the per-sub-task instructions, in order; instruction: a single-task shorthand.

        With neither, the episode is one sub-task without an instruction, which only a text-free policy accepts.
        plan_objects: per sub-task its (target id, related id) instance ids (0 = none); only a privileged (oracle)
        policy reads them, to pick its sub-task's rows of the observation's ground_truth.object_positions.
        """
        if plan is not None and instruction is not None:
            raise ValueError("reset() takes plan or instruction, not both")
        if instruction is not None:
            plan = [instruction]
        if plan is None:
            if self.uses_text:
                raise ValueError("this policy is conditioned on text: call reset(plan=[...]) or reset(instruction=...)")
            plan = [""]
        if isinstance(plan, str) or not isinstance(plan, Sequence):
            raise ValueError(f"plan must be a list of instructions (one per sub-task), got {plan!r:.200}")
        plan = list(plan)
        if not plan:
            raise ValueError("plan has zero sub-tasks; it needs at least one instruction")
        bad = [i for i, p in enumerate(plan) if not isinstance(p, str)]
        if bad:
            raise ValueError(f"plan entries {bad} are not strings: {[plan[i] for i in bad]!r:.200}")
        if isinstance(self.steps_per_subtask, list) and len(self.steps_per_subtask) != len(plan):
            raise ValueError(
                f"steps_per_subtask has {len(self.steps_per_subtask)} entries but the plan has {len(plan)} "
                f"sub-tasks: {plan!r:.200}"
            )
        if self.privileged:
            if plan_objects is None or len(plan_objects) != len(plan):
                raise ValueError(
                    f"this policy reads the true object positions (vision.backbone='oracle'): reset() needs "
                    f"plan_objects, one (target id, related id) per sub-task of the {len(plan)}, got {plan_objects!r}"
                )
            self.plan_objects = [tuple(int(i) for i in ids) for ids in plan_objects]
        self.plan = plan
        self.subtask_index = 0
        self.done = False
        self.steps = 0
        self.n_predictions = 0
        self.last_info: dict[str, Any] = {}
        self._last_action: np.ndarray | None = None
        self._first_chunk = True
        self.policy.reset()
        self._start_subtask()

    @property
    def instruction(self) -> str | None:
        """The instruction of the current sub-task; None once the plan is done (and held)."""
        return None if self.done and self.after_plan == "hold" else self.plan[self.subtask_index]

    def _start_subtask(self) -> None:
        self._subtask_steps = 0
        self._chunk: np.ndarray | None = None  # (k, D) being executed (naive / align / shift)
        self._valid: np.ndarray | None = None  # (k,)
        self._cursor = 0  # index in _chunk of the next action
        self._remaining = 0  # actions left to execute from _chunk before re-planning
        self._ensembler.reset()
        self._checker.reset()

    # ---- one control step -------------------------------------------------------------------------------------

    def __call__(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        """obs: {observation.images.<cam>: (H, W, 3) uint8, observation.state: (S,) float} -> action (D,) float32."""
        t0 = time.perf_counter()
        if self.plan is None:
            raise RuntimeError("no plan yet: call reset(plan=[...]) before the first step")
        info: dict[str, Any] = {
            "replanned": False,
            "chunk_index": None,
            "i_star": None,
            "start": None,
            "held": False,
            "switched": None,
            "policy_latency_s": 0.0,
            "subtask_index": self.subtask_index,
        }
        if self.done and self.after_plan == "hold":
            # The plan is finished: stay where the last action put the robot rather than act on no instruction.
            if self._last_action is None:
                raise RuntimeError("the plan is done and no action was ever returned; call reset()")
            self.steps += 1
            info.update(held=True, valid_prob=float("nan"))
            return self._finish(self._last_action, info, t0)

        state = self._check_obs(obs)
        if not np.isfinite(state).all():
            bad = np.where(~np.isfinite(state))[0].tolist()
            if self.on_nan == "raise" or self._last_action is None:
                why = "" if self.on_nan == "raise" else " (on_nan='hold' but there is no previous action to hold)"
                raise ValueError(f"'{OBS_STATE}' has non-finite values at dims {bad}: {state.tolist()}{why}")
            # Hold: the executing chunk was planned from observations we can no longer check against; re-plan
            # from the next good one. The ensembler only advances, so its chunks stay aligned with time.
            self._remaining = 0
            self._ensembler.skip()
            info.update(held=True, valid_prob=float("nan"))
            info["switched"] = self._end_step(None)
            return self._finish(self._last_action, info, t0)

        if self.execution == "ensemble":
            actions, valid, info["policy_latency_s"] = self._predict(obs)
            action, valid_prob = self._ensembler.update(actions, valid)
            info["replanned"] = True
        else:
            if self._remaining == 0:
                self._plan_chunk(obs, state, info)
            i = self._cursor
            action, valid_prob = self._chunk[i], float(self._valid[i])
            info["chunk_index"] = i
            self._cursor += 1
            self._remaining -= 1
        # Clipped: an ensemble of probabilities can leave [0, 1] by a rounding error.
        valid_prob = min(max(valid_prob, 0.0), 1.0)
        info["valid_prob"] = valid_prob
        self._last_action = np.array(action, dtype=np.float32)
        info["switched"] = self._end_step(valid_prob)
        return self._finish(self._last_action, info, t0)

    def predict_chunk(self, obs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The whole chunk the policy predicts for `obs` under the current sub-task's instruction, executing none of
        it (no step is counted, nothing is ensembled): actions (k, D) float32 in the dataset's units, valid_prob (k,).
        For diagnostics such as `evaluation.diagnose`; a controller steps with `__call__`."""
        if self.plan is None:
            raise RuntimeError("no plan yet: call reset(plan=[...]) before predict_chunk")
        self._check_obs(obs)
        actions, valid, _ = self._predict(obs)
        return actions, valid

    def _finish(self, action: np.ndarray, info: dict, t0: float) -> np.ndarray:
        info.update(done=self.done, step=self.steps, latency_s=time.perf_counter() - t0)
        self.last_info = info
        return action.copy()

    def _plan_chunk(self, obs: Mapping[str, np.ndarray], state: np.ndarray, info: dict) -> None:
        """Predict a chunk and choose where execution starts in it (naive: 0; align/shift: i* + offset)."""
        actions, valid, info["policy_latency_s"] = self._predict(obs)
        k = actions.shape[0]
        if self.n_action_steps > k:
            raise ValueError(f"n_action_steps={self.n_action_steps} is longer than the predicted chunk (k={k})")
        start = 0
        if self.execution in ("align", "shift") and not self._first_chunk:
            i_star = align_index(state, actions, self.align_dims, self.align_window)
            if self.execution == "shift":
                actions = shift_chunk(actions, state, self.align_dims, anchor=i_star)
            start = aligned_start(i_star, self.offset, k)
            info.update(i_star=i_star, start=start)
        self._chunk, self._valid = actions, valid
        self._cursor, self._remaining = start, min(self.n_action_steps, k - start)
        self._first_chunk = False
        info["replanned"] = True

    def _end_step(self, valid_prob: float | None) -> str | None:
        """Count the step, run the switching rule; switch sub-task if it fires. Returns the reason or None."""
        self.steps += 1
        self._subtask_steps += 1
        if self.done:  # after_plan="continue": the last sub-task's policy runs on, nothing left to switch to
            return None
        reason = None
        if self.switching == "fixed":
            n = self.steps_per_subtask
            n = n[self.subtask_index] if isinstance(n, list) else n
            if self._subtask_steps >= n:
                reason = "fixed"
        elif valid_prob is not None and self._checker.update(1.0 - valid_prob):
            reason = "mask"
        if reason is None and self.max_steps_per_subtask is not None:
            if self._subtask_steps >= self.max_steps_per_subtask:
                reason = "budget"
        if reason is not None:
            if self.after_plan == "continue" and self.subtask_index + 1 == len(self.plan):
                self.done = True  # the index stays on the last sub-task, whose chunks keep executing
                return reason
            self.subtask_index += 1
            self.done = self.subtask_index >= len(self.plan)
            self._start_subtask()
        return reason

    # ---- policy I/O (the conversions: models/observation.py) -------------------------------------------------

    def _check_obs(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        """Raise ValueError naming the key, expected vs got; returns observation.state as (S,) float32."""
        return check_observation(obs, self.cameras, self.image_size, self.state_dim)

    @torch.inference_mode()
    def _predict(self, obs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, float]:
        """One policy call on a batch of 1. Returns actions (k, D) float32, valid_prob (k,) float32, seconds."""
        task = self.plan[self.subtask_index]
        batch = observation_batch(obs, self.cameras, task, self.device)
        if self.privileged:
            batch.update(privileged_inputs(obs, self.plan_objects[self.subtask_index], self.device))
        t0 = time.perf_counter()
        out = self.policy.predict_action_chunk(batch)
        self.n_predictions += 1
        actions, valid = chunk_arrays(out, self.action_dim, task)
        seconds = time.perf_counter() - t0  # includes the device -> host copy, i.e. the wait for the device
        return actions, valid, seconds


def _is_int(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


def _is_pos_int(x: Any) -> bool:
    return _is_int(x) and x >= 1
