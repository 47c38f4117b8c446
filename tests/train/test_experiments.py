"""The ablation presets (configs/experiment/): every one composes to a typed cell, the cells of a table do
not collide, and one preset runs end to end (debug sizes) into a results file with its command."""

import json
import shlex
import subprocess
import sys
from enum import Enum
from itertools import product
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from evaluation.report import TABLES, render_results
from train.config import Config, referral_label, register_configs

ROOT = Path(__file__).resolve().parents[2]
PRESETS = sorted(p.stem for p in (ROOT / "configs" / "experiment").glob("*.yaml") if not p.stem.startswith("_"))


def _sweeps(command: str) -> list[tuple[str, list[str]]]:
    """The cells of a `python -m train -m key=a,b ...` command: (preset, overrides) for every combination."""
    words = shlex.split(command)
    assert words[:4] == [".venv/bin/python", "-m", "train", "-m"], command
    presets, axes = [], []
    for word in words[4:]:
        key, values = word.split("=", 1)
        if key == "+experiment":
            presets = values.split(",")
        else:
            axes.append([f"{key}={v}" for v in values.split(",")])
    return [(preset, list(combo)) for preset in presets for combo in product(*axes)]


# Each table's cells, as its README reproduce command(s) sweep them.
SWEEPS = {spec.name: [cell for command in spec.reproduce for cell in _sweeps(command)] for spec in TABLES}


def _compose(preset: str, overrides: list[str]) -> Config:
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = compose("config", overrides=[f"+experiment={preset}", *overrides])
    OmegaConf.resolve(cfg)
    return OmegaConf.to_object(cfg)


def test_a_referral_label_is_the_plain_share_unless_the_draw_is_set():
    # Every cell recorded before the draw's settings has the share as a number: a rerun keeps replacing its row.
    assert referral_label(0.5, False, 0.0, 1) == 0.5 and isinstance(referral_label(0.0, False, 0.0, 1), float)
    assert referral_label(0.5, True, 1.0, 3) == "0.5 + related + look-alikes 1.0 x3"
    assert referral_label(0.5, False, 0.5, 1) == "0.5 + look-alikes 0.5"
    cell = _compose("recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_lookalikes", [])
    assert cell.results.cell["referral"] == "0.5 + related + look-alikes 1.0 x3"
    assert _compose("shift_all_referral", []).results.cell["referral"] == 0.5


def test_every_preset_is_in_a_reproduce_command():
    assert {preset for cells in SWEEPS.values() for preset, _ in cells} == set(PRESETS)
    assert all(SWEEPS.values())


@pytest.mark.slow
@pytest.mark.parametrize("table", sorted(SWEEPS))
def test_the_cells_of_a_table_compose_with_distinct_labels_and_outputs(table):
    spec = next(s for s in TABLES if s.name == table)
    labels, outputs = [], []
    for preset, overrides in SWEEPS[table]:
        cfg = _compose(preset, overrides)
        assert cfg.results.table == spec.results_name, preset
        assert set(spec.rows) <= set(cfg.results.cell), (preset, cfg.results.cell)
        labels.append(tuple(cfg.results.cell[k] for k in spec.rows))
        outputs.append(cfg.evaluate_dir or str(Path(cfg.workdir) / "evaluate"))
        # The preset's sweep values reach the config (no silent no-op override).
        for override in overrides:
            key, value = override.split("=")
            if key != "policy":
                node = cfg
                for part in key.split("."):
                    node = node[part] if isinstance(node, dict) else getattr(node, part)  # cfg.policy is a dict
                if isinstance(node, bool):
                    assert str(node).lower() == value, (preset, override)  # Hydra spells booleans false/true
                elif isinstance(node, Enum):
                    assert node.value == value, (preset, override)  # `stage=evaluate` reaches Stage.evaluate
                elif isinstance(node, float):
                    assert node == float(value), (preset, override)  # `fit.ema_decay=0` reaches a float field as 0.0
                else:
                    assert str(node) == value, (preset, override)
    assert len(set(labels)) == len(labels), labels
    assert len(set(outputs)) == len(outputs), outputs
    # The README's "not run" rows are exactly the cells these commands make.
    assert set(spec.planned) == set(labels) and len(spec.planned) == len(labels), (spec.planned, labels)
    if spec.results:  # a view of another table's cells: each of them is one of that table's planned cells
        owner = next(s for s in TABLES if s.name == spec.results)
        assert set(spec.planned) <= set(owner.planned), (spec.planned, owner.planned)


@pytest.mark.slow
@pytest.mark.parametrize("table", sorted(SWEEPS))
def test_every_cell_s_evaluation_settings_are_accepted_by_the_inference_wrapper(table):
    """What stage=evaluate hands InferencePolicy (execution, offset, switching, eval.policy_opts) is valid for
    each cell, e.g. switching=mask does not get the fixed rule's steps_per_subtask."""
    import torch

    from data.keys import ACTION, OBS_STATE
    from models.inference import InferencePolicy
    from models.policy import make_policy
    from models.tiny import TINY_ACT

    stats = {key: {"mean": [0.0] * 4, "std": [1.0] * 4} for key in (OBS_STATE, ACTION)}
    for preset, overrides in SWEEPS[table]:
        cfg = _compose(preset, overrides)
        tiny = {
            **TINY_ACT,
            "cameras": ["top"],
            "state_dim": 4,
            "action_dim": 4,
            "image_size": [32, 32],
            "chunk_size": cfg.policy["chunk_size"],
            "n_action_steps": cfg.policy["n_action_steps"],
            "text": {"mode": "none"},
            "use_bca": False,
        }
        torch.manual_seed(0)
        ev = cfg.eval
        InferencePolicy(
            make_policy("act", tiny, stats),
            execution=ev.execution,
            offset=ev.offset,
            switching=ev.switching,
            **ev.policy_opts,
        )


def test_cells_that_share_a_training_share_its_workdir():
    # Tables 2, 4 and 5 reuse table 1's triplets run; table 5's two_pick_place cells are table 3's mask cells.
    triplets = _compose("views_triplets", ["collect.episodes=75"])
    for preset, overrides in (("chunking", []), ("encoders_dora", []), ("pi_pick_place", ["policy=act"])):
        assert _compose(preset, overrides).workdir == triplets.workdir, preset
    assert _compose("encoders_dora", []).evaluate_dir is None and triplets.evaluate_dir is None
    for policy in ("act", "pi"):
        mask = _compose("switching", [f"policy={policy}", "eval.switching=mask"])
        pi = _compose("pi_two_pick_place", [f"policy={policy}"])
        assert (pi.workdir, pi.evaluate_dir) == (mask.workdir, mask.evaluate_dir)
    # Cells that train differently never share a workdir.
    trained = [_compose(p, o) for p, o in SWEEPS["views"] + SWEEPS["encoders"][1:]]
    assert len({c.workdir for c in trained}) == len(trained)


def _run_debug_cell(tmp_path: Path, train_cli, preset: str, *overrides: str) -> tuple[Path, tuple[str, ...]]:
    """Run `+experiment=<preset>` at debug sizes into tmp_path (workdir w, data_workdir data) -> (its results folder,
    the arguments it ran with)."""
    results = tmp_path / "results"
    args = (
        f"+experiment={preset}",
        "debug=true",
        f"workdir={tmp_path / 'w'}",
        f"data_workdir={tmp_path / 'data'}",
        f"results.dir={results}",
        "eval.workers=1",
        "collect.contact_sheet=false",
        *overrides,
    )
    proc = train_cli(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return results, args


@pytest.mark.slow
def test_an_experiment_preset_runs_end_to_end_into_its_results_file(tmp_path, train_cli):
    """`+experiment=tuning` at debug sizes: data, fit, export, evaluate, and the cell with its command."""
    results, args = _run_debug_cell(tmp_path, train_cli, "tuning", "triplets.preview=false")
    assert sorted(p.name for p in (tmp_path / "data").iterdir() if not p.name.startswith(".")) == [
        "collect",
        "segment",
        "triplets",
    ]
    assert not (tmp_path / "w" / "collect").exists() and (tmp_path / "w" / "evaluate" / "metrics.json").is_file()
    table = json.loads((results / "tuning.json").read_text())
    (cell,) = table["cells"]
    # The labels are the preset's settings; debug=true shrank the run, so the cell says it is a debug run.
    assert cell["labels"] == {
        "demos": 75,
        "steps": 1500,
        "backbone_lr": 1e-4,
        "features": "layer4",
        "norm": "frozen_bn",
        "distractors": 3,
        "image": "96x128",
        "cameras": "top+wrist",
    }
    assert cell["debug"] is True
    assert cell["command"] == ".venv/bin/python -m train " + " ".join(args)
    assert cell["eval"]["episodes"] == 1 and cell["presets"]["clean"]["episodes"] == 1
    assert cell["fit"]["steps"] == 6 and cell["fit"]["train_episodes"] >= 1
    metrics = json.loads((tmp_path / "w" / "evaluate" / "metrics.json").read_text())
    assert cell["presets"]["clean"]["successes"] == metrics["presets"]["clean"]["successes"]
    # A debug run is never shown as a result.
    with pytest.raises(ValueError, match="debug run"):
        render_results(results)


def test_run_ablations_runs_every_reproduce_command_in_table_order():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "run_ablations.py"), "--dry-run", "--", "eval.episodes=3"],
        capture_output=True,
        text=True,
        check=True,
    )
    printed = [line[2:] for line in proc.stdout.splitlines() if line.startswith("$ ")]
    assert printed == [f"{command} eval.episodes=3" for spec in TABLES for command in spec.reproduce]
    bad = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "run_ablations.py"), "--dry-run", "--tables", "nope"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "unknown tables ['nope']" in bad.stderr


def test_referrals_are_refused_for_a_policy_that_would_ignore_them():
    from data.errors import ConfigError
    from train.fit_stage import check_fit_settings

    check_fit_settings(_compose("shift_all_referral", []))  # the ACT focus policy, localisation on: accepted
    for override, says in (
        ("policy.localization.enabled=false", "localisation off"),
        ("policy.vision.backbone=oracle", "backbone 'oracle'"),
    ):
        with pytest.raises(ConfigError, match=r"fit\.data\.referral=0\.5 trains an ACT focus backbone") as err:
            check_fit_settings(_compose("shift_all_referral", [override]))
        assert says in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
def test_the_referral_cell_runs_end_to_end_and_trains_on_referrals(tmp_path, train_cli):
    """`+experiment=shift_all_referral` at debug sizes: the fit logs the referral term, the cell says referral 0.5."""
    overrides = ("eval.presets=[clean]", "fit.rollout_every=0")
    results, _ = _run_debug_cell(tmp_path, train_cli, "shift_all_referral", *overrides)
    logged = [json.loads(line) for line in (tmp_path / "w" / "fit" / "metrics.jsonl").read_text().splitlines()]
    assert any("loc_ref_ce" in row for row in logged)
    (cell,) = json.loads((results / "shift.json").read_text())["cells"]
    assert cell["labels"]["referral"] == 0.5 and cell["labels"]["window"] == 0


@pytest.mark.slow
def test_pi_s_oracle_rung_runs_end_to_end_reading_positions_and_no_pixels(tmp_path, train_cli):
    """`+experiment=ladder_pi_oracle` at debug sizes: π with the true positions as its prefix tokens, fitted, exported
    and evaluated through the privileged inference path; its cell says so."""
    results, _ = _run_debug_cell(tmp_path, train_cli, "ladder_pi_oracle", "fit.rollout_every=0")
    exported = json.loads((tmp_path / "w" / "export" / "config.json").read_text())
    assert exported["policy"] == "pi" and exported["config"]["vision"]["backbone"] == "oracle"
    assert exported["config"]["language"]["fusion"] == "late"
    (cell,) = json.loads((results / "ladder.json").read_text())["cells"]
    assert cell["labels"]["rung"] == "pi late oracle" and cell["labels"]["backbone"] == "oracle"
    assert cell["presets"]["clean"]["episodes"] >= 1
