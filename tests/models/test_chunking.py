"""models/chunking.py on hand-made chunks: the alignment rule, the shift variant, ensembling, the completion checker."""

from __future__ import annotations

import numpy as np
import pytest

from models.chunking import (
    CompletionChecker,
    TemporalEnsembler,
    align_index,
    aligned_start,
    ensemble_weights,
    shift_chunk,
)


def _line_chunk(k: int = 10, gripper: float = 0.5) -> np.ndarray:
    """(k, 4): x = 0.1·i, y = z = 0, gripper constant — pose i is at x = 0.1·i."""
    chunk = np.zeros((k, 4), np.float32)
    chunk[:, 0] = 0.1 * np.arange(k)
    chunk[:, 3] = gripper
    return chunk


# ---- align_index --------------------------------------------------------------------------------------------


def test_align_index_is_the_argmin_of_the_euclidean_distance():
    chunk = _line_chunk()
    assert align_index(np.array([0.31, 0.0, 0.0, 0.0]), chunk, dims=(0, 1, 2)) == 3
    assert align_index(np.array([-1.0, 0.0, 0.0, 0.0]), chunk, dims=(0, 1, 2)) == 0
    assert align_index(np.array([5.0, 0.0, 0.0, 0.0]), chunk, dims=(0, 1, 2)) == 9
    # Euclidean over all chosen dims: x alone says step 2, x and y together say step 1.
    chunk2 = np.array([[0.0, 0.0], [0.2, 1.0], [0.6, 0.0]])
    assert align_index(np.array([0.55, 0.9]), chunk2) == 1
    assert align_index(np.array([0.55, 0.9]), chunk2, dims=[0]) == 2


def test_align_index_uses_only_the_configured_dims():
    chunk = _line_chunk()
    chunk[:, 3] = np.linspace(1.0, 0.0, 10)  # the gripper would pull the match towards the end
    pose = np.array([0.2, 0.0, 0.0, 0.0])
    assert align_index(pose, chunk, dims=(0, 1, 2)) == 2
    assert align_index(pose, chunk) != 2  # all dims: the gripper counts too
    assert align_index(pose, chunk, dims=[3]) == 9


def test_align_index_tie_takes_the_earliest_step():
    chunk = np.array([[0.0], [1.0], [0.0], [1.0]])
    assert align_index(np.array([0.0]), chunk) == 0
    assert align_index(np.array([0.5]), chunk) == 0


def test_align_index_window_keeps_a_returning_path_from_skipping_ahead():
    # Descend, close and lift back: z of a grasp chunk, gripper closing half way. At the top the whole-chunk argmin
    # is the lift's end (the grasp would be skipped); within the first steps it is the start.
    z = np.array([0.10, 0.08, 0.06, 0.04, 0.03, 0.03, 0.03, 0.05, 0.07, 0.09, 0.101])
    chunk = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
    top = np.array([0.0, 0.0, 0.1009])
    assert align_index(top, chunk) == 10
    assert align_index(top, chunk, window=5) == 0
    assert align_index(np.array([0.0, 0.0, 0.05]), chunk, window=5) == 2
    assert align_index(top, chunk, window=100) == 10  # a window longer than the chunk is the whole chunk
    with pytest.raises(ValueError, match="window"):
        align_index(top, chunk, window=0)


def test_align_index_bad_input():
    chunk = _line_chunk()
    with pytest.raises(ValueError, match="dims"):
        align_index(np.zeros(4), chunk, dims=(0, 7))
    with pytest.raises(ValueError, match="chunk_poses"):
        align_index(np.zeros(4), np.zeros((0, 4)))
    with pytest.raises(ValueError, match="current_pose is not finite"):
        align_index(np.array([np.nan, 0, 0, 0]), chunk, dims=(0, 1, 2))
    bad = chunk.copy()
    bad[4, 1] = np.nan
    with pytest.raises(ValueError, match="chunk_poses is not finite"):
        align_index(np.zeros(4), bad, dims=(0, 1, 2))


# ---- aligned_start --------------------------------------------------------------------------------------------


def test_aligned_start_adds_the_offset():
    assert aligned_start(3, 2, 10) == 5
    assert aligned_start(0, 2, 10) == 2
    assert aligned_start(3, 0, 10) == 3


def test_aligned_start_past_the_end_clamps_to_the_last_step():
    assert aligned_start(7, 2, 10) == 9  # exactly the last step: no clamping needed
    assert aligned_start(8, 2, 10) == 9
    assert aligned_start(9, 2, 10) == 9
    assert aligned_start(0, 10, 10) == 9


def test_aligned_start_bad_input():
    with pytest.raises(ValueError, match="i_star"):
        aligned_start(10, 2, 10)
    with pytest.raises(ValueError, match="offset"):
        aligned_start(0, -1, 10)


# ---- shift_chunk ----------------------------------------------------------------------------------------------


def test_shift_chunk_lands_the_anchor_on_p_and_keeps_the_gripper():
    chunk = _line_chunk(gripper=0.7)
    chunk[:, 3] = np.linspace(0.0, 1.0, 10)
    p = np.array([0.33, 0.05, -0.02, 0.0], np.float32)  # gripper state 0.0 must not leak into the command
    out = shift_chunk(chunk, p, dims=(0, 1, 2), anchor=3)
    np.testing.assert_allclose(out[3, :3], p[:3], atol=1e-7)
    # Every step moved by the same vector; relative motion is preserved.
    np.testing.assert_allclose(out[:, :3] - chunk[:, :3], np.tile([0.03, 0.05, -0.02], (10, 1)), atol=1e-6)
    np.testing.assert_array_equal(out[:, 3], chunk[:, 3])
    assert out.dtype == chunk.dtype and out.shape == chunk.shape
    assert chunk[3, 0] == pytest.approx(0.3)  # the input is not modified


def test_shift_chunk_default_anchor_is_the_first_step():
    chunk = _line_chunk()
    out = shift_chunk(chunk, np.array([1.0, 2.0, 3.0, 9.0]), dims=(0, 1, 2))
    np.testing.assert_allclose(out[0], [1.0, 2.0, 3.0, 0.5])
    with pytest.raises(ValueError, match="anchor"):
        shift_chunk(chunk, np.zeros(4), dims=(0, 1, 2), anchor=10)


# ---- ensembling -----------------------------------------------------------------------------------------------


def test_ensemble_weights_are_act_exponential_oldest_first():
    w = ensemble_weights(4, m=0.01)
    expected = np.exp(-0.01 * np.arange(4))
    np.testing.assert_allclose(w, expected / expected.sum())
    assert w.sum() == pytest.approx(1.0)
    assert np.all(np.diff(w) < 0)  # i = 0, the oldest prediction, weighs the most
    np.testing.assert_allclose(ensemble_weights(3, m=0.0), [1 / 3] * 3)
    assert np.all(np.diff(ensemble_weights(3, m=-0.5)) > 0)  # negative m favours the newest
    np.testing.assert_allclose(ensemble_weights(1), [1.0])
    with pytest.raises(ValueError):
        ensemble_weights(0)


def test_temporal_ensembler_averages_every_prediction_of_a_step():
    k, m = 3, 0.5
    ens = TemporalEnsembler(m)
    # Chunk predicted at step t holds the value 10·t + i for step t + i, and validity 1 − 0.1·i.
    chunks = [np.array([[10.0 * t + i] for i in range(k)]) for t in range(5)]
    valid = np.array([1.0, 0.9, 0.8])
    outs = [ens.update(c, valid) for c in chunks]
    # Step 0: only chunk 0 -> its step 0.
    assert outs[0][0][0] == pytest.approx(0.0) and outs[0][1] == pytest.approx(1.0)
    # Step 1: chunk 0 (oldest, its step 1 = 1) and chunk 1 (its step 0 = 10).
    w = ensemble_weights(2, m)
    assert outs[1][0][0] == pytest.approx(w[0] * 1 + w[1] * 10)
    assert outs[1][1] == pytest.approx(w[0] * 0.9 + w[1] * 1.0)
    # Step 4: chunks 2, 3, 4 cover it (chunk 2 at its step 2 = 22, chunk 3 at 1 = 31, chunk 4 at 0 = 40).
    w = ensemble_weights(3, m)
    assert outs[4][0][0] == pytest.approx(w @ [22.0, 31.0, 40.0])
    assert outs[4][1] == pytest.approx(w @ [0.8, 0.9, 1.0])
    assert outs[4][0].dtype == np.float32 and outs[4][0].shape == (1,)


def test_temporal_ensembler_skip_and_reset():
    ens = TemporalEnsembler(0.0)
    ens.update(np.array([[0.0], [1.0], [2.0]]))
    ens.skip()  # step 1 is held: no prediction, time still advances
    action, prob = ens.update(np.array([[20.0], [21.0], [22.0]]))  # step 2: chunk 0 step 2 (= 2) and this one
    assert action[0] == pytest.approx((2.0 + 20.0) / 2) and prob == pytest.approx(1.0)
    ens.reset()
    action, _ = ens.update(np.array([[5.0], [6.0]]))
    assert action[0] == pytest.approx(5.0)
    with pytest.raises(ValueError, match="valid_prob"):
        ens.update(np.zeros((2, 1)), np.zeros(3))


# ---- completion checker ---------------------------------------------------------------------------------------


def test_checker_switches_after_exactly_n_invalid_steps():
    checker = CompletionChecker(n=3, threshold=0.75)
    assert [checker.update(p) for p in (0.9, 0.8, 0.76)] == [False, False, True]
    assert checker.complete and checker.update(0.0)  # latched until reset
    checker.reset()
    assert not checker.complete and checker.streak == 0


def test_checker_does_not_switch_on_n_minus_1():
    checker = CompletionChecker(n=3, threshold=0.75)
    assert not any(checker.update(p) for p in (0.9, 0.9))
    assert checker.streak == 2


def test_checker_needs_strictly_above_the_threshold():
    checker = CompletionChecker(n=3, threshold=0.75)
    assert not any(checker.update(0.75) for _ in range(10))  # equal is not above
    assert not any(checker.update(0.5) for _ in range(10))


def test_checker_valid_step_in_between_resets_the_count():
    checker = CompletionChecker(n=3, threshold=0.75)
    seq = [0.9, 0.9, 0.1, 0.9, 0.9, 0.75, 0.9, 0.9]
    assert not any(checker.update(p) for p in seq)
    assert checker.update(0.9)  # the third of the final streak


def test_checker_bad_input():
    with pytest.raises(ValueError, match="n"):
        CompletionChecker(n=0)
    with pytest.raises(ValueError, match="threshold"):
        CompletionChecker(threshold=1.0)
    with pytest.raises(ValueError, match="invalid_prob"):
        CompletionChecker().update(float("nan"))
