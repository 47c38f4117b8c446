"""InferencePolicy's sub-task switching: the mask head's completion check, fixed lengths, the step budget."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.inference import K, obs, stub, tiny_act

from data.keys import TASK
from models.inference import InferencePolicy


@pytest.fixture
def act():
    return tiny_act()


def test_mask_switches_after_exactly_n_invalid_executed_steps(act, monkeypatch):
    # Sub-task 0, chunk 0 (k = 8, all executed): invalid = 0, 0, .9, .9, 0 (resets), .9, .9, .9 -> switch at step 8.
    seqs = {0: [1, 1, 0.1, 0.1, 1, 0.1, 0.1, 0.1]}
    calls = stub(monkeypatch, act, valid_fn=lambda c: np.array(seqs.get(c, [0.0] * K), np.float32))
    wrapper = InferencePolicy(act, execution="naive", n_action_steps=K)
    wrapper.reset(plan=["grasp", "place"])
    for t in range(7):
        wrapper(obs())
        assert wrapper.subtask_index == 0 and wrapper.last_info["switched"] is None, t
    assert wrapper._checker.streak == 2  # n − 1: not yet
    wrapper(obs())
    assert wrapper.subtask_index == 1 and wrapper.last_info["switched"] == "mask"
    assert wrapper.last_info["subtask_index"] == 0 and not wrapper.done and wrapper.instruction == "place"
    # The queue was reset: the next step predicts anew, with the next instruction.
    wrapper(obs())
    assert len(calls) == 2 and calls[1][TASK] == ["place"] and wrapper.last_info["replanned"]
    wrapper(obs())
    assert not wrapper.done
    last = wrapper(obs())
    assert wrapper.done and wrapper.subtask_index == 2 and wrapper.instruction is None
    # Once done the policy is not run again; the last action is held.
    held = wrapper(obs())
    assert len(calls) == 2 and wrapper.last_info["held"] and wrapper.last_info["done"]
    np.testing.assert_array_equal(held, last)


def test_after_plan_continue_runs_the_last_sub_task_s_policy_on(act, monkeypatch):
    """after_plan="continue": once the last sub-task is called done, its instruction keeps planning chunks (a world
    whose success the env decides must not be held by an early completion) and nothing switches again."""
    calls = stub(monkeypatch, act, valid_fn=lambda c: np.zeros(K, np.float32))  # "invalid" throughout
    wrapper = InferencePolicy(
        act, execution="naive", switching="fixed", steps_per_subtask=[2, 2], after_plan="continue"
    )
    wrapper.reset(plan=["a", "b"])
    reasons = []
    for _ in range(4):
        wrapper(obs())
        reasons.append(wrapper.last_info["switched"])
    assert reasons == [None, "fixed", None, "fixed"] and wrapper.done
    at_done = len(calls)
    for _ in range(2 * K):  # past any chunk planned before the plan ended
        wrapper(obs())
        assert wrapper.last_info["switched"] is None and not wrapper.last_info["held"] and wrapper.last_info["done"]
    assert wrapper.subtask_index == 1 and wrapper.instruction == "b"
    assert len(calls) > at_done and all(c[TASK] == ["b"] for c in calls[at_done:])  # "b" plans on
    with pytest.raises(ValueError, match=r"after_plan must be one of \('hold', 'continue'\), got 'stop'"):
        InferencePolicy(act, after_plan="stop")


def test_mask_never_switches_at_or_below_the_threshold(act, monkeypatch):
    stub(monkeypatch, act, valid_fn=lambda c: np.full(K, 0.25, np.float32))  # invalid = 0.75 exactly
    wrapper = InferencePolicy(act, execution="align")
    for _ in range(30):
        wrapper(obs())
    assert wrapper.subtask_index == 0 and not wrapper.done


def test_ensemble_switches_on_the_ensembled_valid_prob(act, monkeypatch):
    stub(monkeypatch, act, valid_fn=lambda c: np.full(K, 0.0 if c >= 2 else 1.0, np.float32))
    wrapper = InferencePolicy(act, execution="ensemble", ensemble_m=0.0, completion_n=1, completion_threshold=0.5)
    wrapper(obs())  # chunks {0}: valid 1
    wrapper(obs())  # {0, 1}: valid 1
    wrapper(obs())  # {0, 1, 2}: valid 2/3 -> invalid 1/3
    wrapper(obs())  # {0, 1, 2, 3}: valid 1/2 -> invalid 1/2, not above
    assert not wrapper.done
    wrapper(obs())  # {0..4}: valid 2/5 -> invalid 0.6 > 0.5
    assert wrapper.done and wrapper.last_info["switched"] == "mask"


def test_fixed_switching_ignores_the_mask(act, monkeypatch):
    stub(monkeypatch, act, valid_fn=lambda c: np.zeros(K, np.float32))  # the mask says "invalid" throughout
    wrapper = InferencePolicy(act, execution="naive", switching="fixed", steps_per_subtask=[2, 3])
    wrapper.reset(plan=["a", "b"])
    reasons = []
    for _ in range(5):
        wrapper(obs())
        reasons.append(wrapper.last_info["switched"])
    assert reasons == [None, "fixed", None, None, "fixed"] and wrapper.done
    wrapper = InferencePolicy(act, execution="naive", switching="fixed", steps_per_subtask=4)
    wrapper.reset(plan=["a", "b", "c"])
    for t in range(12):
        assert wrapper.subtask_index == t // 4
        wrapper(obs())
    assert wrapper.done
    with pytest.raises(ValueError, match="steps_per_subtask has 2 entries but the plan has 3"):
        InferencePolicy(act, switching="fixed", steps_per_subtask=[2, 3]).reset(plan=["a", "b", "c"])


def test_step_budget_is_the_fallback(act, monkeypatch):
    stub(monkeypatch, act)  # always valid: the checker never fires
    wrapper = InferencePolicy(act, execution="align", max_steps_per_subtask=5)
    wrapper.reset(plan=["a", "b"])
    for _ in range(4):
        wrapper(obs())
    assert wrapper.subtask_index == 0
    wrapper(obs())
    assert wrapper.subtask_index == 1 and wrapper.last_info["switched"] == "budget"
    for _ in range(5):
        wrapper(obs())
    assert wrapper.done and wrapper.subtask_index == 2
