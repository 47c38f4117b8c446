"""Hydra multirun through hydra-submitit-launcher's local executor: each job runs and leaves a status file."""

import json

import pytest

# These fits read a triplets dataset without its segment output: no localisation targets to learn from.
NO_LOCALISATION = ("policy.localization.enabled=false", "policy.vision.position_teacher=0")


@pytest.mark.slow
def test_submitit_local_multirun_of_two_tiny_fits(triplets, tmp_path, train_cli):
    tiny = {
        "dim_model": 32,
        "n_heads": 2,
        "dim_feedforward": 64,
        "n_encoder_layers": 1,
        "n_vae_encoder_layers": 1,
        "chunk_size": 8,
        "n_action_steps": 4,
    }
    proc = train_cli(
        "-m",
        "hydra/launcher=local",
        "hydra.launcher.timeout_min=10",
        "stage=fit",
        "seed=0,1",
        f"workdir={tmp_path}/seed_${{seed}}",
        f"fit.dataset={triplets}",
        *NO_LOCALISATION,
        "logger=none",
        "fit.steps=2",
        "fit.save_every=2",
        "fit.batch_size=2",
        "policy.text.mode=none",
        "policy.use_bca=false",
        *[f"policy.{k}={v}" for k, v in tiny.items()],
    )
    statuses = sorted(tmp_path.rglob("status.json"))
    records = [json.loads(p.read_text()) for p in statuses]
    logs = "\n".join(p.read_text()[-1500:] for p in tmp_path.rglob("*_log.*"))
    assert proc.returncode == 0, f"{proc.stdout[-1500:]}\n{proc.stderr[-3000:]}\n{records}\n{logs}"
    assert [r["status"] for r in records] == ["completed", "completed"], f"{records}\n{logs}"
    for seed in (0, 1):
        assert (tmp_path / f"seed_{seed}" / "fit" / "checkpoints" / "last").is_file()


@pytest.mark.slow
def test_submitit_job_killed_mid_run_resumes_when_relaunched(triplets, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    args = [
        sys.executable,
        "-m",
        "train",
        "-m",
        "hydra/launcher=local",
        "hydra.launcher.timeout_min=10",
        "stage=fit",
        "seed=0",
        f"workdir={tmp_path}",
        f"fit.dataset={triplets}",
        *NO_LOCALISATION,
        "logger=none",
        "fit.steps=10",
        "fit.save_every=2",
        "fit.batch_size=2",
        "policy.text.mode=none",
        "policy.use_bca=false",
        "policy.dim_model=32",
        "policy.n_heads=2",
        "policy.dim_feedforward=64",
        "policy.chunk_size=8",
        "policy.n_action_steps=4",
    ]
    env = {**os.environ, "PYTHONPATH": str(root)}
    first = subprocess.Popen(
        args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    pointer = tmp_path / "fit" / "checkpoints" / "last"
    deadline = time.time() + 300
    while time.time() < deadline and not (pointer.is_file() and pointer.read_text().strip() >= "000002"):
        time.sleep(0.05)
    os.killpg(first.pid, signal.SIGKILL)  # the launcher and its job: a node that went away
    first.wait()
    killed_at = pointer.read_text().strip()
    assert killed_at < "000010"

    again = subprocess.run(args, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    logs = "".join(p.read_text() for p in tmp_path.rglob("*_log.out"))
    assert f"resuming from step {int(killed_at)}" in logs
    assert pointer.read_text().strip() == "000010"
