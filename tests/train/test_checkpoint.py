import json
import random

import numpy as np
import pytest
import torch

from models.checkpoint_files import CheckpointError, load_model_state, read_policy_config
from train.checkpoint import last_checkpoint, load_training_state, save_checkpoint


def _setup(seed=0):
    torch.manual_seed(seed)
    model = torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2))
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-2)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda s: 1.0 / (1 + s))
    return model, optimizer, scheduler


def _train(model, optimizer, scheduler, steps):
    for _ in range(steps):
        x = torch.randn(16, 4)
        loss = torch.nn.functional.dropout(model(x), 0.2).pow(2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        scheduler.step()


def test_resume_from_checkpoint_equals_uninterrupted(tmp_path):
    model, optimizer, scheduler = _setup()
    _train(model, optimizer, scheduler, 6)
    reference = {k: v.clone() for k, v in model.state_dict().items()}

    model, optimizer, scheduler = _setup()
    _train(model, optimizer, scheduler, 3)
    random.random(), np.random.rand()
    save_checkpoint(tmp_path, 3, "toy", {"width": 8}, model.state_dict(), optimizer, scheduler)
    _train(model, optimizer, scheduler, 2)  # work after the checkpoint that a kill throws away

    fresh, optimizer, scheduler = _setup(seed=123)
    checkpoint = last_checkpoint(tmp_path)
    load_model_state(fresh, checkpoint)
    state = load_training_state(checkpoint, optimizer, scheduler)
    assert state.step == 3 and scheduler.last_epoch == 3
    _train(fresh, optimizer, scheduler, 3)
    for key, value in fresh.state_dict().items():
        assert torch.equal(value, reference[key]), key


def test_checkpoint_is_data_not_pickle(tmp_path):
    model, optimizer, scheduler = _setup()
    _train(model, optimizer, scheduler, 1)
    folder = save_checkpoint(tmp_path, 1, "toy", {"width": 8}, model.state_dict(), optimizer, scheduler)
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    assert files == [
        "pretrained_model/config.json",
        "pretrained_model/model.safetensors",
        "training_state/optimizer.safetensors",
        "training_state/rng.safetensors",
        "training_state/state.json",
    ]
    assert read_policy_config(folder) == {"format_version": 1, "policy": "toy", "config": {"width": 8}, "data": {}}
    json.loads((folder / "training_state" / "state.json").read_text())


def test_last_pointer_and_pruning(tmp_path):
    model, optimizer, scheduler = _setup()
    for step in (1, 2, 3, 4):
        save_checkpoint(tmp_path, step, "toy", {}, model.state_dict(), optimizer, scheduler, keep_last=2)
    assert last_checkpoint(tmp_path).name == "000004"
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == ["000003", "000004", "last"]


def test_a_half_written_checkpoint_is_never_last(tmp_path):
    model, optimizer, scheduler = _setup()
    save_checkpoint(tmp_path, 1, "toy", {}, model.state_dict(), optimizer, scheduler)
    # A kill during the next save leaves its temporary folder; `last` still names the complete one.
    (tmp_path / "checkpoints" / ".000002.tmp" / "pretrained_model").mkdir(parents=True)
    assert last_checkpoint(tmp_path).name == "000001"


def test_shape_mismatch_names_the_key(tmp_path):
    model, optimizer, scheduler = _setup()
    folder = save_checkpoint(tmp_path, 1, "toy", {}, model.state_dict(), optimizer, scheduler)
    other = torch.nn.Sequential(torch.nn.Linear(4, 16), torch.nn.ReLU(), torch.nn.Linear(16, 2))
    with pytest.raises(CheckpointError, match=r"0.weight: checkpoint \(8, 4\) vs model \(16, 4\)"):
        load_model_state(other, folder)


# A checkpoint on a real full disk: a 1.2 MB tmpfs, mounted in a private mount namespace (`unshare -rm`, no root
# needed where user namespaces are allowed). The first checkpoint (~0.8 MB) fits, the second does not.
_FULL_DISK_SCRIPT = """
import torch
from pathlib import Path
from models.checkpoint_files import CheckpointError
from train.checkpoint import last_checkpoint, save_checkpoint
run = Path({run!r})
model = torch.nn.Linear(256, 256, bias=False)
optimizer = torch.optim.Adam(model.parameters())
model(torch.randn(2, 256)).sum().backward()
optimizer.step()
scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda s: 1.0)
save_checkpoint(run, 1, "p", {{}}, model.state_dict(), optimizer, scheduler)
try:
    save_checkpoint(run, 2, "p", {{}}, model.state_dict(), optimizer, scheduler)
except CheckpointError as err:
    print("ERROR", err)
print("LAST", last_checkpoint(run).name, sorted(p.name for p in (run / "checkpoints").iterdir()))
"""


def _can_mount_a_private_tmpfs(where) -> bool:
    import shutil
    import subprocess

    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(
        ["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=64k tmpfs {where}"], capture_output=True
    )
    return probe.returncode == 0


def test_a_full_disk_at_a_checkpoint_is_one_line_and_keeps_the_last(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    disk = tmp_path / "disk"
    disk.mkdir()
    if not _can_mount_a_private_tmpfs(disk):
        pytest.skip("no private mount namespace here (unshare -rm) to make a small full disk")
    root = Path(__file__).resolve().parents[2]
    script = _FULL_DISK_SCRIPT.format(run=str(disk / "fit"))
    proc = subprocess.run(
        ["unshare", "-rm", "sh", "-c", f'mount -t tmpfs -o size=1200k tmpfs {disk} && exec "$0" -c "$1"',
         sys.executable, script],
        capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(root)}, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    error = next(line for line in proc.stdout.splitlines() if line.startswith("ERROR"))
    assert "no space left on the device writing" in error and "checkpoint 2 needs about 1 MB" in error, error
    assert "the last checkpoint (000001) is kept" in error
    assert "\n" not in error.strip()
    # The half-written second checkpoint is gone; `last` still names the first.
    assert "LAST 000001 ['000001', 'last']" in proc.stdout, proc.stdout
