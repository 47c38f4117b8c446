import json
import os
import subprocess
import sys
import textwrap

import pytest

from train.atomic import MARKER, StageOutputError, build_atomically, read_marker


def _writer(content: str, calls: list):
    def build(tmp):
        calls.append(tmp)
        tmp.mkdir()
        (tmp / "data.txt").write_text(content)
        return {"n": len(content)}

    return build


def test_builds_into_place_with_marker(tmp_path):
    calls = []
    out = build_atomically(tmp_path, "collect", {"a": 1}, _writer("x", calls), log=lambda m: None)
    assert out.path == tmp_path / "collect" and not out.reused
    assert (out.path / "data.txt").read_text() == "x"
    record = read_marker(out.path)
    assert record["settings"] == {"a": 1} and record["summary"] == {"n": 1}
    assert not list(tmp_path.glob(".collect.tmp-*"))


def test_rerun_reuses_and_says_so(tmp_path):
    calls, messages = [], []
    build_atomically(tmp_path, "collect", {"a": 1}, _writer("x", calls), log=messages.append)
    out = build_atomically(tmp_path, "collect", {"a": 1}, _writer("y", calls), log=messages.append)
    assert out.reused and len(calls) == 1
    assert (out.path / "data.txt").read_text() == "x"
    assert any("reusing" in m for m in messages)


def test_a_completed_output_is_reused_while_another_run_holds_the_stage(tmp_path):
    """Two cells of a sweep sharing data_workdir start together: the one that only reuses must not fail."""
    import fcntl

    build_atomically(tmp_path, "collect", {"a": 1}, _writer("x", []), log=lambda m: None)
    with open(tmp_path / ".collect.lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)  # another process building or checking 'collect'
        out = build_atomically(tmp_path, "collect", {"a": 1}, _writer("y", []), log=lambda m: None)
        assert out.reused and (out.path / "data.txt").read_text() == "x"
        # Anything that has to build still waits its turn: it is refused while the stage is held.
        with pytest.raises(StageOutputError, match="another run is working on 'collect'"):
            build_atomically(tmp_path, "collect", {"a": 2}, _writer("z", []), overwrite=True, log=lambda m: None)


def test_other_settings_refuse_without_overwrite(tmp_path):
    build_atomically(tmp_path, "collect", {"a": 1}, _writer("x", []), log=lambda m: None)
    with pytest.raises(StageOutputError, match=r"a: 1 -> 2.*overwrite=true"):
        build_atomically(tmp_path, "collect", {"a": 2}, _writer("y", []), log=lambda m: None)


def test_a_setting_added_after_the_output_is_a_difference_only_once_it_is_on(tmp_path):
    quiet = {"log": lambda m: None}
    build_atomically(tmp_path, "collect", {"a": 1, "old": 0.2}, _writer("x", []), **quiet)
    # Added since, and off: the output predates it but holds the same thing.
    added_off = {"a": 1, "old": 0.2, "offset": 0.0, "extra": {"flag": False, "names": []}}
    assert build_atomically(tmp_path, "collect", added_off, _writer("y", []), **quiet).reused
    with pytest.raises(StageOutputError, match=r"offset: None -> 0.02"):
        build_atomically(tmp_path, "collect", {**added_off, "offset": 0.02}, _writer("y", []), **quiet)
    # A renamed setting is a difference on both sides, whatever its new value.
    with pytest.raises(StageOutputError, match=r"new: None -> 'auto'; old: 0.2 -> None"):
        build_atomically(tmp_path, "collect", {"a": 1, "new": "auto"}, _writer("y", []), **quiet)


def test_overwrite_replaces(tmp_path):
    build_atomically(tmp_path, "collect", {"a": 1}, _writer("x", []), log=lambda m: None)
    out = build_atomically(tmp_path, "collect", {"a": 2}, _writer("y", []), overwrite=True, log=lambda m: None)
    assert (out.path / "data.txt").read_text() == "y"
    assert read_marker(out.path)["settings"] == {"a": 2}
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")) == ["collect"]


def test_failed_build_leaves_nothing_that_looks_done(tmp_path):
    def build(tmp):
        tmp.mkdir()
        (tmp / "half.txt").write_text("half")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        build_atomically(tmp_path, "collect", {}, build, log=lambda m: None)
    assert not (tmp_path / "collect").exists()
    assert not list(tmp_path.glob(".collect.tmp-*"))


def test_killed_build_is_replaced_on_rerun(tmp_path):
    # A real SIGKILL mid-build: the child writes into its temp folder and kills itself.
    script = textwrap.dedent(
        f"""
        import os, signal
        from pathlib import Path
        from train.atomic import build_atomically
        def build(tmp):
            tmp.mkdir()
            (tmp / "half.txt").write_text("half")
            os.kill(os.getpid(), signal.SIGKILL)
        build_atomically(Path({str(tmp_path)!r}), "collect", {{}}, build)
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], cwd=os.getcwd())
    assert proc.returncode == -9
    assert not (tmp_path / "collect").exists()
    assert len(list(tmp_path.glob(".collect.tmp-*"))) == 1
    messages = []
    out = build_atomically(tmp_path, "collect", {}, _writer("x", []), log=messages.append)
    assert (out.path / "data.txt").read_text() == "x"
    assert not list(tmp_path.glob(".collect.tmp-*"))
    assert any("incomplete leftover" in m for m in messages)


def test_foreign_folder_is_not_touched(tmp_path):
    (tmp_path / "collect").mkdir()
    (tmp_path / "collect" / "mine.txt").write_text("user data")
    with pytest.raises(StageOutputError, match="not a completed 'collect' output"):
        build_atomically(tmp_path, "collect", {}, _writer("x", []), log=lambda m: None)
    assert (tmp_path / "collect" / "mine.txt").read_text() == "user data"


def test_workdir_that_is_a_file(tmp_path):
    target = tmp_path / "file"
    target.write_text("")
    with pytest.raises(StageOutputError, match="is a file"):
        build_atomically(target, "collect", {}, _writer("x", []), log=lambda m: None)


def test_marker_is_json(tmp_path):
    out = build_atomically(tmp_path, "collect", {"t": (1, 2)}, _writer("x", []), log=lambda m: None)
    assert json.loads((out.path / MARKER).read_text())["settings"] == {"t": [1, 2]}
