"""InferencePolicy: batching, each execution mode, the alignment rule in the loop, bad input,
from_pretrained's contract, and a short real rollout in the tabletop env around a tiny random ACT."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest
import torch
from helpers.inference import N_STEPS, STATS, TINY, H, K, W, line_chunk, obs, stub, tiny_act

from data.keys import OBS_STATE, TASK, image_key
from models.chunking import ensemble_weights
from models.inference import InferencePolicy
from models.policy import make_policy


@pytest.fixture
def act():
    return tiny_act()


# ---- every mode, real tiny ACT ----------------------------------------------------------------------------------


@pytest.mark.parametrize("execution", ["naive", "ensemble", "align", "shift"])
def test_each_mode_returns_a_d_action(act, execution):
    wrapper = InferencePolicy(act, execution=execution)
    for t in range(6):
        action = wrapper(obs(seed=t))
        assert action.shape == (4,) and action.dtype == np.float32 and np.isfinite(action).all()
        info = wrapper.last_info
        assert 0.0 <= info["valid_prob"] <= 1.0 and info["latency_s"] >= info["policy_latency_s"] >= 0.0
        assert info["step"] == t + 1 and not info["held"]
    assert wrapper.n_predictions == (6 if execution == "ensemble" else 2)


def test_batch_is_chw_uint8_with_batch_dim_and_the_current_instruction(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="naive")
    wrapper.reset(plan=["grasp the cube", "place the cube"])
    o = obs(state=(0.1, 0.2, 0.3, 0.4))
    wrapper(o)
    batch = calls[0]
    img = batch[image_key("top")]
    assert img.dtype == torch.uint8 and tuple(img.shape) == (1, 3, H, W)
    assert torch.equal(img[0], torch.from_numpy(o[image_key("top")]).permute(2, 0, 1))
    assert batch[OBS_STATE].dtype == torch.float32 and tuple(batch[OBS_STATE].shape) == (1, 4)
    assert batch[TASK] == ["grasp the cube"]


def test_naive_replans_every_n_action_steps(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="naive")  # n_action_steps from the config: 4 of k = 8
    actions = [wrapper(obs()) for _ in range(12)]
    assert len(calls) == 3
    expected = np.concatenate([line_chunk(c)[:N_STEPS] for c in range(3)])
    np.testing.assert_array_equal(np.stack(actions), expected)


def test_naive_n_action_steps_override_and_replanned_flag(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="naive", n_action_steps=3)
    flags, index = [], []
    for _ in range(7):
        wrapper(obs())
        flags.append(wrapper.last_info["replanned"])
        index.append(wrapper.last_info["chunk_index"])
    assert len(calls) == 3 and flags == [True, False, False, True, False, False, True]
    assert index == [0, 1, 2, 0, 1, 2, 0]


def test_ensemble_predicts_every_step_and_averages(act, monkeypatch):
    calls = stub(monkeypatch, act)
    m = 0.1
    wrapper = InferencePolicy(act, execution="ensemble", ensemble_m=m)
    a0, a1, a2 = (wrapper(obs()) for _ in range(3))
    assert len(calls) == 3
    np.testing.assert_allclose(a0, line_chunk(0)[0])
    w = ensemble_weights(3, m)  # step 2: chunk 0 at its step 2 (oldest), chunk 1 at 1, chunk 2 at 0
    expected = w[0] * line_chunk(0)[2] + w[1] * line_chunk(1)[1] + w[2] * line_chunk(2)[0]
    np.testing.assert_allclose(a2, expected, rtol=1e-6)
    assert wrapper.last_info["chunk_index"] is None and wrapper.last_info["replanned"]


# ---- alignment in the loop --------------------------------------------------------------------------------------


def test_align_starts_the_next_chunk_at_i_star_plus_offset(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="align", offset=2)
    first = [wrapper(obs()) for _ in range(N_STEPS)]
    # The first chunk of an episode has no predecessor: it runs from index 0.
    np.testing.assert_array_equal(np.stack(first), line_chunk(0)[:N_STEPS])
    assert wrapper.last_info["i_star"] is None
    # The robot is now at x = 0.31 (pose dims x, y, z; the gripper state is ignored): i* = 3, start = 5.
    at = (0.31, 1.0, 0.0, 0.9)
    a = wrapper(obs(state=at))
    assert len(calls) == 2 and wrapper.last_info["i_star"] == 3 and wrapper.last_info["start"] == 5
    np.testing.assert_array_equal(a, line_chunk(1)[5])
    # Execution stops at the chunk end (steps 5, 6, 7: 3 < n_action_steps), then re-plans.
    rest = [wrapper(obs(state=at)) for _ in range(2)]
    np.testing.assert_array_equal(np.stack(rest), line_chunk(1)[6:8])
    assert len(calls) == 2
    wrapper(obs(state=(0.0, 2.0, 0.0, 0.0)))
    assert len(calls) == 3 and wrapper.last_info["i_star"] == 0 and wrapper.last_info["start"] == 2


def test_align_window_limits_where_i_star_is_looked_for(act, monkeypatch):
    stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="align", offset=1, align_window=3)
    for _ in range(N_STEPS):
        wrapper(obs())
    wrapper(obs(state=(0.61, 1.0, 0.0, 0.0)))  # nearest step 6, but only steps 0..2 are searched
    assert wrapper.last_info["i_star"] == 2 and wrapper.last_info["start"] == 3
    with pytest.raises(ValueError, match="align_window"):
        InferencePolicy(act, execution="align", align_window=0)


def test_align_past_the_end_executes_the_last_action_then_replans(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="align", offset=2)
    for _ in range(N_STEPS):
        wrapper(obs())
    far = (5.0, 1.0, 0.0, 0.0)  # beyond the chunk's end: i* = 7, 7 + 2 clamps to 7
    a = wrapper(obs(state=far))
    assert wrapper.last_info["i_star"] == 7 and wrapper.last_info["start"] == 7
    np.testing.assert_array_equal(a, line_chunk(1)[7])
    wrapper(obs(state=far))
    assert len(calls) == 3 and wrapper.last_info["replanned"]


def test_shift_translates_the_chunk_onto_p(act, monkeypatch):
    stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="shift", offset=2)
    for _ in range(N_STEPS):
        wrapper(obs())
    p = np.array([0.33, 1.2, 0.05, 0.9], np.float32)  # closest step 3 = (0.3, 1, 0); gripper state is not a pose
    a = wrapper(obs(state=p))
    assert wrapper.last_info["i_star"] == 3 and wrapper.last_info["start"] == 5
    chunk = line_chunk(1)
    expected = chunk[5].copy()
    expected[:3] += p[:3] - chunk[3, :3]
    np.testing.assert_allclose(a, expected, atol=1e-6)
    assert a[3] == chunk[5, 3]  # gripper command untouched


def test_reset_starts_a_fresh_episode(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="align", max_steps_per_subtask=1)
    wrapper(obs())
    assert wrapper.done
    wrapper.reset(instruction="again")
    assert not wrapper.done and wrapper.subtask_index == 0 and wrapper.plan == ["again"]
    wrapper(obs(state=(5.0, 0, 0, 0)))
    # After reset the first chunk is not aligned again.
    assert len(calls) == 2 and wrapper.last_info["i_star"] is None and wrapper.last_info["chunk_index"] == 0


# ---- bad input --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda o: o.pop(image_key("top")), r"missing key 'observation\.images\.top'"),
        (lambda o: o.pop(OBS_STATE), r"missing key 'observation\.state'"),
        (lambda o: o.update({image_key("top"): np.zeros((3, H, W), np.uint8)}), r"images\.top.*\(32, 32, 3\).*got"),
        (lambda o: o.update({image_key("top"): np.zeros((H, W, 3), np.float32)}), r"images\.top.*uint8.*float32"),
        (lambda o: o.update({OBS_STATE: np.zeros(3, np.float32)}), r"observation\.state.*\(4,\).*got shape \(3,\)"),
        (lambda o: o.update({OBS_STATE: np.zeros(4, np.int64)}), r"observation\.state.*float.*int64"),
    ],
)
def test_bad_observation_names_the_key(act, mutate, match):
    wrapper = InferencePolicy(act)
    o = obs()
    mutate(o)
    with pytest.raises(ValueError, match=match):
        wrapper(o)


def test_float64_state_and_extra_keys_are_accepted(act):
    o = obs()
    o[OBS_STATE] = o[OBS_STATE].astype(np.float64)
    o["ground_truth.object_positions"] = np.zeros((3, 3))
    assert InferencePolicy(act)(o).shape == (4,)


def test_nan_raise(act):
    wrapper = InferencePolicy(act, on_nan="raise")
    wrapper(obs())
    with pytest.raises(ValueError, match=r"observation\.state' has non-finite values at dims \[1\]"):
        wrapper(obs(state=(0.0, np.nan, 0.1, 0.0)))


def test_nan_hold_returns_the_last_action_and_replans_after(act, monkeypatch):
    calls = stub(monkeypatch, act)
    wrapper = InferencePolicy(act, execution="naive", on_nan="hold")
    with pytest.raises(ValueError, match="no previous action to hold"):
        wrapper(obs(state=(np.nan, 0, 0, 0)))  # first step: nothing to hold
    a0 = wrapper(obs())
    a1 = wrapper(obs(state=(np.inf, 0, 0, 0)))
    np.testing.assert_array_equal(a1, a0)
    assert wrapper.last_info["held"] and wrapper.last_info["step"] == 2 and len(calls) == 1
    wrapper(obs())  # the chunk planned before the glitch is dropped: a fresh one
    assert len(calls) == 2 and wrapper.last_info["replanned"]


def test_bad_plan(act):
    wrapper = InferencePolicy(act)
    with pytest.raises(ValueError, match="zero sub-tasks"):
        wrapper.reset(plan=[])
    with pytest.raises(ValueError, match="list of instructions"):
        wrapper.reset(plan="grasp the cube")
    with pytest.raises(ValueError, match="not both"):
        wrapper.reset(plan=["a"], instruction="b")
    with pytest.raises(ValueError, match="not strings"):
        wrapper.reset(plan=["a", 3])


def test_text_policy_needs_a_plan(act, monkeypatch):
    monkeypatch.setattr(act.config.text, "mode", "dora")  # only `use_text` is read by the wrapper
    wrapper = InferencePolicy(act)
    with pytest.raises(RuntimeError, match="reset"):
        wrapper(obs())
    with pytest.raises(ValueError, match="conditioned on text"):
        wrapper.reset()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"execution": "smooth"}, "execution must be one of"),
        ({"offset": -1}, "offset must be"),
        ({"align_dims": (0, 4)}, "align_dims"),
        ({"n_action_steps": K + 1}, "n_action_steps"),
        ({"switching": "fixed"}, "steps_per_subtask"),
        ({"steps_per_subtask": 5}, "only used with switching='fixed'"),
        ({"completion_threshold": 1.0}, "completion_threshold"),
        ({"max_steps_per_subtask": 0}, "max_steps_per_subtask"),
        ({"on_nan": "zero"}, "on_nan"),
    ],
)
def test_bad_settings(act, kwargs, match):
    with pytest.raises(ValueError, match=match):
        InferencePolicy(act, **kwargs)


def test_non_finite_policy_output_is_an_error(act, monkeypatch):
    stub(monkeypatch, act, chunk_fn=lambda c: np.full((K, 4), np.nan, np.float32))
    with pytest.raises(RuntimeError, match="non-finite"):
        InferencePolicy(act, on_nan="hold")(obs())


# ---- loading ----------------------------------------------------------------------------------------------------


def test_from_pretrained_uses_load_exported(act, monkeypatch):
    seen = []

    def load_exported(path, device="cpu"):
        seen.append((path, device))
        return act, {"format_version": 1}

    monkeypatch.setitem(sys.modules, "models.export", types.SimpleNamespace(load_exported=load_exported))
    wrapper = InferencePolicy.from_pretrained("checkpoints/demo", execution="naive", n_action_steps=2)
    assert seen == [("checkpoints/demo", "cpu")] and wrapper.policy is act and wrapper.meta == {"format_version": 1}
    assert wrapper.execution == "naive" and wrapper.n_action_steps == 2 and not wrapper.policy.training


# ---- a real rollout ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("execution", ["align", "ensemble"])
def test_tabletop_rollout_plumbing(act, execution):
    from data.sim.env import TabletopEnv

    env = TabletopEnv(task="pick_place", n_distractors=1, height=H, width=W, cameras=("top",), render_masks=False)
    try:
        o, _ = env.reset(seed=0)
        wrapper = InferencePolicy(act, execution=execution, max_steps_per_subtask=12)
        plan = [st.instruction for st in env.task_spec.subtasks]
        wrapper.reset(plan=plan)
        for _ in range(30):
            action = wrapper(o)
            assert action.shape == env.action_space.shape and action.dtype == np.float32
            o, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        assert wrapper.steps == 30 and wrapper.done and wrapper.subtask_index == len(plan) == 2
    finally:
        env.close()


# ---- the oracle rung ------------------------------------------------------------------------------------------


def test_oracle_policy_reads_its_sub_tasks_true_object_positions():
    from data.keys import FOCUS_POSITIONS, FOCUS_PRESENT, GT_OBJECT_POSITIONS

    torch.manual_seed(0)
    oracle = make_policy("act", {**TINY, "vision": {"backbone": "oracle"}}, STATS)
    assert oracle.config.privileged
    wrapper = InferencePolicy(oracle, execution="naive")
    with pytest.raises(ValueError, match="plan_objects"):
        wrapper.reset(plan=[""])
    wrapper.reset(plan=["", ""], plan_objects=[(2, 0), (2, 1)])
    with pytest.raises(ValueError, match=GT_OBJECT_POSITIONS):
        wrapper(obs())
    seen = []
    real = oracle.predict_action_chunk
    oracle.predict_action_chunk = lambda batch: seen.append(batch) or real(batch)
    positions = np.array([[0.1, 0.2, 0.0], [0.3, -0.1, 0.02], [0.0, 0.0, 0.0]], np.float32)
    wrapper({**obs(), GT_OBJECT_POSITIONS: positions})
    # Sub-task 0 is about instance 2 (row 1) with no related object.
    np.testing.assert_array_equal(seen[0][FOCUS_POSITIONS][0].numpy(), [positions[1], [0.0, 0.0, 0.0]])
    assert seen[0][FOCUS_PRESENT][0].tolist() == [True, False]
    # Other positions, other actions: the policy reads them.
    batch = {k: v.clone() if torch.is_tensor(v) else v for k, v in seen[0].items()}
    with torch.no_grad():
        a = oracle.predict_action_chunk(batch)["action"]
        batch[FOCUS_POSITIONS][0, 0] += 0.2
        b = oracle.predict_action_chunk(batch)["action"]
    assert not torch.allclose(a, b)
