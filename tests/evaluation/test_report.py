"""The results section: cells recorded from metrics, tables rendered from the JSON, the README kept in step."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from data.errors import ConfigError
from evaluation.metrics import wilson_interval
from evaluation.report import BEGIN, END, TABLES, render_results, update_readme
from evaluation.results import ResultsConfig, record_cell, validate_results

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"


def _preset(successes: int, n: int, jump: float = 0.01) -> dict:
    lo, hi = wilson_interval(successes, n)
    return {
        "episodes": n,
        "successes": successes,
        "success_rate": successes / n,
        "success_ci95": [lo, hi],
        "plan_done_rate": 0.5,
        "subtask_success": [
            {"index": 0, "kind": "grasp", "success_rate": 0.9},
            {"index": 1, "kind": "place", "success_rate": successes / n},
        ],
        "steps_to_success": 55.0 if successes else None,
        "episode_steps": 70.0,
        "boundary_jump": {"boundary": {"mean": jump}, "within": {"mean": jump / 4}},
        "jerk": {"rms": 12.5},
        "switches": {"mask": 3},
    }


def _metrics(tmp_path: Path, presets: dict, name: str = "metrics.json") -> Path:
    path = tmp_path / name
    metrics = {
        "policy": "act",
        "policy_config": {"chunk_size": 20},
        "eval": {
            "task": "pick_place",
            "episodes": 5,
            "execution": "align",
            "offset": 2,
            "switching": "mask",
            "max_steps": None,
        },
        "presets": presets,
    }
    path.write_text(json.dumps(metrics))
    return path


def _fit_record() -> dict:
    return {
        "settings": {"dataset": "/d", "fit": {"steps": 100, "batch_size": 16}},
        "summary": {"samples_per_s": 20.0, "step_time_s": 80.0, "train_episodes": [0, 1, 2], "val_episodes": [3]},
    }


def test_record_cell_replaces_the_cell_with_the_same_labels(tmp_path):
    cfg = ResultsConfig(table="views", cell={"demos": 25, "views": "full"}, dir=str(tmp_path / "r"), command="cmd a")
    path = record_cell(cfg, _metrics(tmp_path, {"clean": _preset(1, 5)}), _fit_record())
    record_cell(cfg, _metrics(tmp_path, {"clean": _preset(3, 5)}), _fit_record())
    other = ResultsConfig(table="views", cell={"demos": 75, "views": "full"}, dir=str(tmp_path / "r"), command="cmd b")
    record_cell(other, _metrics(tmp_path, {"clean": _preset(4, 5)}), None)
    cells = json.loads(path.read_text())["cells"]
    assert [c["labels"] for c in cells] == [{"demos": 25, "views": "full"}, {"demos": 75, "views": "full"}]
    first = cells[0]
    assert first["presets"]["clean"]["successes"] == 3 and first["command"] == "cmd a"
    assert first["fit"] == {
        "dataset": "/d",
        "steps": 100,
        "batch_size": 16,
        "samples_per_s": 20.0,
        "step_time_s": 80.0,
        "train_episodes": 3,
        "val_episodes": 1,
        "final": {},
    }
    assert "CPU cores" in first["machine"] and cells[1]["fit"] == {}


def test_a_cell_recorded_before_a_label_existed_reads_as_its_default(tmp_path):
    # Table 0's first cell predates `features`; it ran with layer4, which LABEL_DEFAULTS says.
    old = {"demos": 75, "steps": 3000, "backbone_lr": 1e-4, "cameras": "top+wrist"}
    path = record_cell(
        ResultsConfig(table="tuning", cell=old, dir=str(tmp_path / "r")), _metrics(tmp_path, {"clean": _preset(0, 5)})
    )
    layer3 = ResultsConfig(table="tuning", cell={**old, "features": "layer3"}, dir=str(tmp_path / "r"))
    record_cell(layer3, _metrics(tmp_path, {"clean": _preset(2, 5)}))
    rows = [line for line in render_results(tmp_path / "r").splitlines() if line.startswith("| 75 ") and "/5 =" in line]
    assert [r.split(" | ")[3] for r in rows] == ["layer3", "layer4"] and "2/5" in rows[0] and "0/5" in rows[1]
    # Rerunning the old cell with the label now spelled out replaces it instead of adding a third row.
    rerun = ResultsConfig(table="tuning", cell={**old, "features": "layer4"}, dir=str(tmp_path / "r"))
    record_cell(rerun, _metrics(tmp_path, {"clean": _preset(1, 5)}))
    cells = json.loads(path.read_text())["cells"]
    assert sorted(c["labels"]["features"] for c in cells) == ["layer3", "layer4"]
    assert next(c for c in cells if c["labels"]["features"] == "layer4")["presets"]["clean"]["successes"] == 1


@pytest.mark.parametrize(
    "cfg, message",
    [
        (ResultsConfig(table="views"), "results.cell"),
        (ResultsConfig(table="../x", cell={"a": 1}), "results.table"),
        (ResultsConfig(table="views", cell={"a": [1, 2]}), "plain strings or numbers"),
    ],
)
def test_bad_results_settings_name_the_setting(cfg, message):
    with pytest.raises(ConfigError, match=message):
        validate_results(cfg)


def test_tables_show_counts_rates_and_wilson_intervals_and_nothing_that_was_not_run(tmp_path):
    out = tmp_path / "r"
    for demos, views, k in ((75, "triplets", 4), (25, "full", 1), (75, "full", 2)):
        cfg = ResultsConfig(
            table="views", cell={"demos": demos, "views": views}, dir=str(out), command=f"c {demos} {views}"
        )
        record_cell(cfg, _metrics(tmp_path, {"clean": _preset(k, 5), "all": _preset(0, 5)}), _fit_record())
    text = render_results(out)
    lo, hi = wilson_interval(4, 5)
    rows = [line for line in text.splitlines() if line.startswith(("| 75 ", "| 25 ")) and "/5 =" in line]
    # Rows in the spec's order (demos as given, views: full before triplets), one cell per preset run.
    assert [r.split(" | ")[:2] for r in rows] == [["| 25", "full"], ["| 75", "full"], ["| 75", "triplets"]]
    assert f"4/5 = 0.80 [{lo:.2f}, {hi:.2f}]" in rows[2] and "0/5 = 0.00" in rows[2]
    # distractors, table, lighting, camera were left out of this cell's evaluation: not a cell that was not run.
    assert rows[2].count("not evaluated") == 4 and "not run" not in rows[2]
    # Every other planned cell of the table is a row of "not run", in the table's row order.
    views = next(s for s in TABLES if s.name == "views")
    section = text.split("### 1. Object-centric views (paper 002")[1].split("###")[0]
    table_rows = [
        line.split(" | ") for line in section.splitlines() if line.startswith("| 25 ") or line.startswith("| 75 ")
    ]
    assert [(int(r[0][2:]), r[1]) for r in table_rows] == sorted(
        views.planned, key=lambda row: (row[0], views.order["views"].index(row[1]))
    )
    unmeasured = [
        r for r in table_rows if (r[0], r[1]) not in (("| 25", "full"), ("| 75", "full"), ("| 75", "triplets"))
    ]
    assert len(unmeasured) == 7 and all(set(r[2:]) == {"not run", "not run |"} for r in unmeasured)
    assert "Fewer than the 50 episodes" in text and "`c 75 triplets`" in text
    # Tables without a file say so instead of showing numbers.
    assert text.count("Not run yet.") == len(TABLES) - 1


def test_update_readme_rewrites_only_its_section(tmp_path):
    out = tmp_path / "r"
    record_cell(
        ResultsConfig(table="chunking", cell={"execution": "align", "offset": 2}, dir=str(out)),
        _metrics(tmp_path, {"clean": _preset(2, 5, 0.02)}),
    )
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nbefore\n\n{BEGIN}\nold\n{END}\n\nafter\n")
    assert update_readme(readme, out, check=True) and "old" in readme.read_text()  # check writes nothing
    assert update_readme(readme, out)
    text = readme.read_text()
    assert text.startswith("# title\n\nbefore\n\n") and text.endswith("\n\nafter\n") and "0.0200" in text
    assert not update_readme(readme, out)
    readme.write_text("# no markers\n")
    with pytest.raises(ValueError, match="no results section"):
        update_readme(readme, out)


def test_the_readme_results_section_is_generated_from_the_committed_json(tmp_path):
    """The README must hold exactly what scripts/results_table.py renders from benchmarks/results/*.json."""
    assert not update_readme(ROOT / "README.md", RESULTS, check=True), "run .venv/bin/python scripts/results_table.py"
    # And the check is real: change one committed number and it fails.
    files = sorted(RESULTS.glob("*.json"))
    if not files:
        pytest.skip("no results committed yet")
    copy = tmp_path / "results"
    shutil.copytree(RESULTS, copy)
    data = json.loads((copy / files[0].name).read_text())
    preset = next(iter(data["cells"][0]["presets"].values()))
    preset["successes"] = (
        preset["episodes"] - preset["successes"] if preset["episodes"] != 2 * preset["successes"] else 0
    )
    (copy / files[0].name).write_text(json.dumps(data))
    assert update_readme(ROOT / "README.md", copy, check=True)
    script = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "results_table.py"), "--check", "--results", str(copy)],
        capture_output=True,
        text=True,
    )
    assert script.returncode == 1 and "out of date" in script.stderr


def test_plots_of_the_shift_views_and_chunking_tables(tmp_path):
    from PIL import Image

    from evaluation.report import PLOTS, plot_results

    out = tmp_path / "r"
    for views, k in (("full", 1), ("triplets", 4)):
        cfg = ResultsConfig(table="views", cell={"demos": 75, "views": views}, dir=str(out))
        record_cell(cfg, _metrics(tmp_path, {"clean": _preset(k, 5), "all": _preset(0, 5)}))
    for augment, k in (("none", 4), ("object+photo+geo", 3)):
        cell = {"views": "full", "augment": augment, "collect": "clean", "robot": False, "demos": 600, "steps": 3000}
        cfg = ResultsConfig(table="shift", cell=cell, dir=str(out))
        record_cell(cfg, _metrics(tmp_path, {"clean": _preset(k, 5), "all": _preset(k - 2, 5)}))
    for execution, offset, jump in (("naive", "—", 0.02), ("align", 2, 0.003), ("align", 5, 0.004)):
        cfg = ResultsConfig(table="chunking", cell={"execution": execution, "offset": offset}, dir=str(out))
        record_cell(cfg, _metrics(tmp_path, {"clean": _preset(0, 5, jump)}))
    written = plot_results(out, tmp_path / "plots")
    assert sorted(p.name for p in written) == sorted(PLOTS.values())
    for path in written:
        assert Image.open(path).size[0] > 300
