"""eval.localisation: the focus backbone's keypoints and 3-D estimate against the simulator's truth, per policy call."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from data.collect.demonstrations import CollectConfig, collect_demonstrations
from data.sim.config import EnvConfig
from evaluation.config import EvalConfig
from evaluation.failures import failure_breakdown, failure_causes
from evaluation.localisation import LOST_PX, FocusProbe, localisation_record, localisation_summary
from evaluation.run import evaluate_policy
from models.export import export_policy
from models.tiny import FROM_DATASET, TINY_ACT
from train.checkpoint import last_checkpoint
from train.loop import FitConfig, fit

ROOT = Path(__file__).resolve().parents[2]
FOCUS = {**TINY_ACT, **FROM_DATASET, "text": {"mode": "none"}, "vision": {"backbone": "focus", "channels": 8}}


def test_a_record_measures_pixels_against_the_mask_centroid_and_cm_against_the_position():
    masks = {"top": np.zeros((48, 64), np.uint8), "wrist": np.zeros((48, 64), np.uint8)}
    masks["top"][10:20, 30:40] = 3  # target: centroid (34.5, 14.5)
    masks["wrist"][0:2, 0:2] = 3  # 4 pixels: just in view
    # keypoints in [-1, 1]: x = (px + 0.5) / W * 2 - 1
    top_target = [(34.5 + 0.5) / 64 * 2 - 1, (14.5 + 3 + 0.5) / 48 * 2 - 1]  # 3 px below the centroid
    focus = {
        "keypoints": np.array([[top_target, [0, 0]], [[-1, -1], [0, 0]]], np.float32),
        "positions": np.array([[0.1, 0.0, 0.02], [0.0, 0.0, 0.0]], np.float32),
    }
    positions = np.zeros((16, 3), np.float32)
    positions[2] = (0.1, 0.03, 0.02)  # instance 3: 3 cm from the estimate
    record = localisation_record(focus, masks, positions, (3, 0), ["top", "wrist"])
    assert record["px"]["top"][0] == pytest.approx(3.0, abs=1e-4)
    assert record["px"]["top"][1] is None and record["cm"][1] is None  # an empty related slot: no error
    assert record["px"]["wrist"][0] == pytest.approx(np.hypot(1.0, 1.0), abs=1e-4)  # (-0.5, -0.5) vs (0.5, 0.5)
    assert record["cm"][0] == pytest.approx(3.0, abs=1e-4)
    masks["wrist"][:] = 0
    assert localisation_record(focus, masks, positions, (3, 0), ["top", "wrist"])["px"]["wrist"][0] is None
    summary = localisation_summary([record, {**record, "px": {"top": [LOST_PX + 1, None], "wrist": [None, None]}}])
    top = summary["px"]["top"]["target"]
    assert top["n"] == 2 and top["median"] == pytest.approx((3.0 + LOST_PX + 1) / 2) and top["lost"] == 0.5
    assert summary["cm"]["target"]["n"] == 2 and summary["calls"] == 2
    # Split by the sub-task being run: where a grasp's target is off is not where a place's is.
    grasp = localisation_record(focus, masks, positions, (3, 0), ["top", "wrist"], kind="grasp")
    place = {**grasp, "kind": "place", "cm": [1.0, None]}
    by_kind = localisation_summary([grasp, place, record])["cm_by_kind"]
    assert set(by_kind) == {"grasp", "place"}  # the record without a kind is in neither
    assert by_kind["grasp"]["target"]["median"] == pytest.approx(3.0, abs=1e-4)
    assert by_kind["place"]["target"]["median"] == 1.0 and by_kind["place"]["related"]["n"] == 0
    assert "branch_cm" not in record and "gate" not in record
    # vision.wrist_ray: the two estimates it mixes, each against the truth, and the gate's weight on the ray.
    head = np.array([[0.1, 0.0, 0.02], [0.0, 0.0, 0.0]], np.float32)  # 3 cm off
    wrist = np.array([[0.1, 0.02, 0.02], [0.0, 0.0, 0.0]], np.float32)  # 1 cm off
    mixed = {**focus, "branches": {"head": head, "wrist": wrist}, "gate": np.array([0.25, 0.5], np.float32)}
    branched = localisation_record(mixed, masks, positions, (3, 0), ["top", "wrist"])
    assert branched["branch_cm"]["head"][0] == pytest.approx(3.0, abs=1e-4)
    assert branched["branch_cm"]["wrist"][0] == pytest.approx(1.0, abs=1e-4)
    assert branched["branch_cm"]["wrist"][1] is None
    assert branched["gate"] == [0.25, 0.5] and branched["cm"] == record["cm"]
    assert "lift_gate" not in branched
    # vision.table_lift: a third estimate and its weight.
    lift = {"head": head, "wrist": wrist, "lift": head + np.float32([0.0, 0.0, 0.02])}
    lifted = localisation_record(
        {**mixed, "branches": lift, "lift_gate": np.array([0.5, 0.1], np.float32)}, masks, positions, (3, 0),
        ["top", "wrist"],
    )  # fmt: skip
    assert lifted["branch_cm"]["lift"][0] == pytest.approx(np.hypot(3.0, 2.0), abs=1e-4)
    assert lifted["lift_gate"] == pytest.approx([0.5, 0.1])
    assert "lift_plain_gate" not in lifted
    # vision.table_lift_both: the plain lift beside the relative one, and its own weight.
    both = localisation_record(
        {**mixed, "branches": {**lift, "lift_plain": head}, "lift_gate": np.array([0.5, 0.1], np.float32),
         "lift_plain_gate": np.array([0.2, 0.3], np.float32)}, masks, positions, (3, 0), ["top", "wrist"],
    )  # fmt: skip
    assert both["branch_cm"]["lift_plain"][0] == pytest.approx(3.0, abs=1e-4)
    assert both["lift_plain_gate"] == pytest.approx([0.2, 0.3])
    assert "robot_px" not in lifted


def test_with_the_gripper_slot_a_record_measures_its_keypoint_against_the_gripper_s_mask():
    """vision.robot_slot: the keypoint after the objects' slots is the gripper's, measured against the centroid of
    the ROBOT_INSTANCE pixels where the gripper is in view, and pooled per camera (what the relative lift reads)."""
    from data.keys import ROBOT_INSTANCE

    masks = {"top": np.zeros((48, 64), np.uint8), "wrist": np.zeros((48, 64), np.uint8)}
    masks["top"][10:20, 30:40] = 3  # the target: centroid (34.5, 14.5)
    masks["top"][30:40, 0:10] = ROBOT_INSTANCE  # the gripper: centroid (4.5, 34.5)
    to_unit = lambda x, y: [(x + 0.5) / 64 * 2 - 1, (y + 0.5) / 48 * 2 - 1]  # noqa: E731
    keypoints = np.zeros((2, 3, 2), np.float32)
    keypoints[0, 0], keypoints[0, 2] = to_unit(34.5, 14.5), to_unit(7.5, 38.5)  # the gripper's 5 px off
    focus = {"keypoints": keypoints, "positions": np.zeros((2, 3), np.float32)}
    positions = np.zeros((16, 3), np.float32)
    record = localisation_record(focus, masks, positions, (3, 0), ["top", "wrist"])
    assert record["px"]["top"][0] == pytest.approx(0.0, abs=1e-3)
    assert record["robot_px"]["top"] == pytest.approx(5.0, abs=1e-3)
    assert record["robot_px"]["wrist"] is None  # no gripper pixels in that view
    pooled = localisation_summary([record, {**record, "robot_px": {"top": 9.0, "wrist": None}}])
    assert pooled["robot_px"]["top"]["median"] == pytest.approx(7.0, abs=1e-3)
    assert pooled["robot_px"]["top"]["lost"] == 0.5 and pooled["robot_px"]["wrist"]["n"] == 0
    assert "robot_px" not in localisation_summary([{k: v for k, v in record.items() if k != "robot_px"}])


def test_the_tail_says_whether_a_miss_picked_another_object_and_how_close_the_gripper_was():
    masks = {"top": np.zeros((48, 64), np.uint8), "wrist": np.zeros((48, 64), np.uint8)}
    masks["top"][10:20, 30:40] = 3
    focus = {
        "keypoints": np.zeros((2, 2, 2), np.float32),
        "positions": np.array([[0.1, 0.0, 0.02], [0.0, 0.0, 0.0]], np.float32),
    }
    positions = np.full((16, 3), 9.0, np.float32)  # absent instances far away
    positions[2] = (0.1, 0.03, 0.02)  # the target (instance 3): 3 cm from the estimate
    positions[4] = (0.1, 0.01, 0.02)  # a distractor 1 cm from the estimate: the estimate picked it
    near = localisation_record(
        focus, masks, positions, (3, 0), ["top", "wrist"], "grasp", ee=np.array([0.1, 0.0, 0.05])
    )
    assert near["other_cm"][0] == pytest.approx(1.0, abs=1e-4) and near["other_cm"][1] is None
    assert near["ee_cm"][0] == pytest.approx(np.hypot(3.0, 3.0), abs=1e-4) and near["ee_cm"][1] is None
    # the estimate (0.1, 0, 0.02) is 3 cm below the gripper at (0.1, 0, 0.05): nearer it than the target, 3 cm away
    assert near["ee_offset_cm"] == [pytest.approx(3.0, abs=1e-4), None]
    positions[4] = 9.0  # no distractor near: the same miss is imprecise, not the wrong object
    far = localisation_record(focus, masks, positions, (3, 0), ["top", "wrist"], "grasp", ee=np.array([0.3, 0.0, 0.2]))
    hit = {**far, "cm": [0.5, None]}
    tail = localisation_summary([near, far, hit])["tail_by_kind"]["grasp"]
    assert tail["n"] == 3
    assert tail["at the object"]["n"] == 1 and tail["at the object"]["lost_wrong_object"] == 1.0
    assert tail["approaching"]["n"] == 2 and tail["approaching"]["lost"] == 0.5
    assert tail["approaching"]["lost_wrong_object"] == 0.0 and tail["approaching"]["share"] == pytest.approx(2 / 3)
    assert tail["approaching"]["lost_seen_by"] == {"top": 1.0, "wrist": 0.0}
    assert tail["closing in"]["n"] == 0 and tail["closing in"]["lost_wrong_object"] is None


@pytest.fixture(scope="module")
def focus_export(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("localisation")
    collect_demonstrations(base / "collect", CollectConfig(episodes=1, workers=0, contact_sheet=False), EnvConfig(), 2)
    cfg = FitConfig(
        repo_id="local/tabletop", steps=1, batch_size=2, save_every=1, val_every=10, warmup_steps=1, logger="none"
    )
    fit(cfg, "act", FOCUS, base / "fit", base / "collect")
    return export_policy(last_checkpoint(base / "fit"), base / "focus", {"name": "focus"})


def test_an_evaluation_with_localisation_checks_every_policy_call(focus_export, tmp_path):
    cfg = EvalConfig(
        episodes=1, presets=["clean"], max_steps=12, workers=1, videos=0, trajectory_steps=0, localisation=True
    )
    metrics = json.loads(evaluate_policy(focus_export, cfg, EnvConfig(), tmp_path / "e").read_text())
    loc = metrics["presets"]["clean"]["localisation"]
    # 12 steps of chunks executed 4 at a time (align may re-plan sooner): one record per forward pass.
    assert loc["calls"] >= 3 and set(loc["px"]) == {"top", "wrist"}
    assert loc["px"]["top"]["target"]["n"] >= 1 and loc["cm"]["target"]["n"] == loc["calls"]
    plain = json.loads(
        evaluate_policy(
            focus_export, EvalConfig(**{**cfg.__dict__, "localisation": False}), EnvConfig(), tmp_path / "p"
        ).read_text()
    )
    assert "localisation" not in plain["presets"]["clean"]
    # Every call's record is kept, with its episode's outcome and step, for questions the summary does not answer.
    calls = [json.loads(line) for line in (tmp_path / "e" / "localisation.jsonl").read_text().splitlines()]
    assert len(calls) == loc["calls"] and [c["t"] for c in calls] == sorted({c["t"] for c in calls})
    assert {(c["preset"], c["episode"]) for c in calls} == {("clean", 0)} and calls[0]["t"] == 0
    assert all(c["ee_cm"][0] is not None and c["other_cm"][0] is not None for c in calls)
    assert not (tmp_path / "p" / "localisation.jsonl").exists()
    # The failure breakdown reads them back: the episode's first grasp call and its layout's look-alikes.
    breakdown = failure_breakdown(tmp_path / "e")["clean"]
    outcome = "success" if metrics["presets"]["clean"]["successes"] else "failure"
    first = next(c for c in calls if c["kind"] == "grasp")
    assert breakdown[outcome]["episodes"] == 1 and breakdown[outcome]["first_cm"] == pytest.approx(first["cm"][0])
    assert breakdown[outcome]["same_colour_distractors"] in (0.0, 1.0, 2.0, 3.0)
    approach = [c for c in calls if c["kind"] == "grasp" and c["ee_cm"][0] > 5.0]
    at_gripper = [c["ee_offset_cm"][0] < c["cm"][0] for c in approach]
    assert breakdown[outcome]["approach_at_gripper"] == (pytest.approx(np.mean(at_gripper)) if approach else None)
    assert breakdown["success" if outcome == "failure" else "failure"]["episodes"] == 0
    with pytest.raises(FileNotFoundError, match="evaluate with eval.localisation=true first"):
        failure_breakdown(tmp_path / "p")
    # The README's command: the same numbers, printed and written beside the evaluation.
    done = subprocess.run(
        [sys.executable, "scripts/diagnose_failures.py", str(tmp_path / "e")],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads((tmp_path / "e" / "failures.json").read_text()) == {"clean": breakdown}
    # Each failed episode's cause and the successes per layout kind, from the same records.
    causes = failure_causes(tmp_path / "e")["clean"]
    assert json.loads((tmp_path / "e" / "failure_causes.json").read_text()) == {"clean": causes}
    assert sum(causes["causes"].values()) == 1 - metrics["presets"]["clean"]["successes"]
    assert sum(v["episodes"] for v in causes["layouts"].values()) == 1
    assert sum(v["successes"] for v in causes["layouts"].values()) == metrics["presets"]["clean"]["successes"]
    assert f"clean        {outcome:8s}        1" in done.stdout
    # The diagnostic never changes what the policy does: the same actions with and without it.
    a = np.load(tmp_path / "e" / "rollouts" / "clean.npz")["ep000/actions"]
    b = np.load(tmp_path / "p" / "rollouts" / "clean.npz")["ep000/actions"]
    np.testing.assert_allclose(a, b, atol=1e-6)


def test_the_probe_keeps_a_wrist_ray_encoder_s_two_estimates_and_gate():
    from types import SimpleNamespace

    import torch

    from models.common.focus import FocusEncoder

    torch.manual_seed(0)
    encoder = FocusEncoder(32, cond_dim=16, n_cameras=2, channels=8, map_pool=4, state_dim=4, wrist_camera=1).eval()
    probe = FocusProbe(SimpleNamespace(policy=encoder, cameras=["top", "wrist"], meta={"config": {}}))
    with torch.no_grad():
        aux = encoder([torch.randn(1, 3, 48, 64) for _ in range(2)], torch.randn(1, 16), state=torch.randn(1, 4))[2]
    kept = probe.take()
    probe.close()
    np.testing.assert_allclose(kept["branches"]["wrist"], aux["position_branches"]["wrist"][0].numpy())
    np.testing.assert_allclose(kept["gate"], aux["wrist_gate"][0].numpy())
    assert kept["positions"].shape == (2, 3)


def test_the_probe_refuses_a_policy_without_a_focus_backbone(tmp_path):
    from models.inference import InferencePolicy

    base = tmp_path
    collect_demonstrations(base / "collect", CollectConfig(episodes=1, workers=0, contact_sheet=False), EnvConfig(), 2)
    cfg = FitConfig(
        repo_id="local/tabletop", steps=1, batch_size=2, save_every=1, val_every=10, warmup_steps=1, logger="none"
    )
    fit(cfg, "act", {**FOCUS, "vision": {"backbone": "resnet18"}}, base / "fit", base / "collect")
    path = export_policy(last_checkpoint(base / "fit"), base / "resnet", {"name": "resnet"})
    with pytest.raises(ValueError, match="eval.localisation=true measures the focus backbone; this policy has none"):
        FocusProbe(InferencePolicy.from_pretrained(path))
