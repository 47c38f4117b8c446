"""`stage=fit`: the one training loop, end to end on tabletop triplets; kill + resume; DDP on 2 CPU processes."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from models.tiny import FROM_DATASET, TINY_ACT
from train.checkpoint import last_checkpoint
from train.local_processes import free_port
from train.loop import FitConfig, fit

# These fits read a triplets dataset without its segment output: no localisation targets to learn from.
NO_LOCALISATION = ("policy.localization.enabled=false", "policy.vision.position_teacher=0")

ROOT = Path(__file__).resolve().parents[2]
# Small enough to take a step in well under a second on 2 cores; dropout and the CVAE off where a test
# compares runs whose random draws legitimately differ (DDP ranks).
TINY = {**TINY_ACT, **FROM_DATASET, "text": {"mode": "none"}}


def _fit_cfg(**overrides) -> FitConfig:
    base = dict(
        repo_id="local/t",
        steps=4,
        batch_size=4,
        warmup_steps=1,
        save_every=2,
        val_every=2,
        log_every=1,
        logger="none",
        lr=1e-3,
        backbone_lr=1e-4,
    )
    return FitConfig(**{**base, **overrides})


@pytest.mark.slow
def test_cli_debug_fit_trains_checkpoints_and_plots(triplets, tmp_path, train_cli):
    proc = train_cli(
        "stage=fit", f"workdir={tmp_path}", "policy=act", "debug=true", f"fit.dataset={triplets}", *NO_LOCALISATION
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    run = tmp_path / "fit"
    checkpoint = last_checkpoint(run)
    assert checkpoint is not None and checkpoint.name == "000006"
    assert (run / "loss_curves.png").is_file() and (run / ".stage_complete.json").is_file()
    weights = load_file(checkpoint / "pretrained_model" / "model.safetensors")
    assert "processor.action_mean" in weights  # normalisation stats live beside the weights
    again = train_cli(
        "stage=fit", f"workdir={tmp_path}", "policy=act", "debug=true", f"fit.dataset={triplets}", *NO_LOCALISATION
    )
    assert again.returncode == 0 and "reusing the completed run" in again.stdout


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_weights(triplets, tmp_path, train_cli):
    args = [
        "stage=fit",
        "policy=act",
        f"fit.dataset={triplets}",
        *NO_LOCALISATION,
        "fit.logger=none",
        "fit.steps=8",
        "fit.save_every=2",
        "fit.batch_size=4",
        "fit.warmup_steps=2",
        *[
            f"policy.{k}={v}"
            for k, v in {
                "dim_model": 32,
                "n_heads": 2,
                "dim_feedforward": 64,
                "n_encoder_layers": 1,
                "n_vae_encoder_layers": 1,
                "chunk_size": 8,
                "n_action_steps": 4,
            }.items()
        ],
        "policy.text.mode=none",
        "policy.use_bca=false",
    ]
    whole = train_cli(*args, f"workdir={tmp_path / 'whole'}")
    assert whole.returncode == 0, whole.stderr[-3000:]

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "train", *args, f"workdir={tmp_path / 'cut'}"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    pointer = tmp_path / "cut" / "fit" / "checkpoints" / "last"
    deadline = time.time() + 300
    while time.time() < deadline and not (pointer.is_file() and pointer.read_text().strip() >= "000004"):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = last_checkpoint(tmp_path / "cut" / "fit").name
    assert killed_at < "000008", "the run finished before it could be killed"

    resumed = train_cli(*args, f"workdir={tmp_path / 'cut'}")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert f"resuming from step {int(killed_at)}" in resumed.stdout
    a = load_file(last_checkpoint(tmp_path / "whole" / "fit") / "pretrained_model" / "model.safetensors")
    b = load_file(last_checkpoint(tmp_path / "cut" / "fit") / "pretrained_model" / "model.safetensors")
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key


@pytest.mark.slow
def test_ddp_two_processes_match_one_on_the_combined_batch(triplets, tmp_path, train_cli):
    """torchrun with 2 CPU processes (gloo), batch 2 each, against one process with batch 4."""
    common = [
        "stage=fit",
        "policy=act",
        f"fit.dataset={triplets}",
        *NO_LOCALISATION,
        "fit.logger=none",
        "fit.steps=2",
        "fit.save_every=2",
        "fit.val_every=100",
        "fit.warmup_steps=1",
        "fit.lr=1e-3",
        *[
            f"policy.{k}={v}"
            for k, v in {
                "dim_model": 32,
                "n_heads": 2,
                "dim_feedforward": 64,
                "n_encoder_layers": 1,
                "chunk_size": 8,
                "n_action_steps": 4,
                "dropout": 0.0,
            }.items()
        ],
        "policy.use_vae=false",
        "policy.text.mode=none",
        "policy.use_bca=false",
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    ddp = subprocess.run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--nproc_per_node=2",
            f"--master_port={free_port()}",
            "-m",
            "train",
            *common,
            "fit.batch_size=2",
            f"workdir={tmp_path / 'ddp'}",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert ddp.returncode == 0, ddp.stderr[-3000:]
    one = train_cli(*common, "fit.batch_size=4", f"workdir={tmp_path / 'one'}")
    assert one.returncode == 0, one.stderr[-3000:]
    # The same two processes started by `python -m train` itself (fit.processes), splitting batch 4.
    local = train_cli(*common, "fit.batch_size=4", "fit.processes=2", f"workdir={tmp_path / 'local'}")
    assert local.returncode == 0, local.stderr[-3000:]
    assert "2 data-parallel processes, batch 2 each" in local.stdout
    b = load_file(last_checkpoint(tmp_path / "one" / "fit") / "pretrained_model" / "model.safetensors")
    for run in ("ddp", "local"):
        a = load_file(last_checkpoint(tmp_path / run / "fit") / "pretrained_model" / "model.safetensors")
        for key in a:
            # Ranks average their per-rank means; with a different count of padded steps per rank this
            # differs from the global mean by a little, hence a tolerance rather than equality.
            torch.testing.assert_close(a[key], b[key], rtol=2e-3, atol=2e-4, msg=f"{run}: {key}")
    summary = json.loads((tmp_path / "local" / "fit" / ".stage_complete.json").read_text())["summary"]
    assert summary["steps"] == 2 and summary["samples_per_s"] > 0


def test_a_failing_local_process_raises_its_own_error_in_the_caller():
    import functools

    from train.local_processes import run_local_processes

    with pytest.raises(ValueError, match="invalid literal"):
        run_local_processes(2, functools.partial(int, "not a number"))


def test_local_processes_refuse_a_batch_they_cannot_split():
    with pytest.raises(ValueError, match="fit.batch_size=5 must split evenly over fit.processes=2"):
        fit(_fit_cfg(batch_size=5, processes=2), "act", TINY, Path("/nonexistent"), Path("/nonexistent"))


def test_nan_loss_stops_with_step_and_keeps_the_last_checkpoint(triplets, tmp_path, monkeypatch):
    from models.act.modeling_act import ActPolicy

    original = ActPolicy.forward

    def poisoned(self, batch, step):
        loss, metrics = original(self, batch, step)
        return (loss * float("nan") if step >= 2 else loss), metrics

    monkeypatch.setattr(ActPolicy, "forward", poisoned)
    with pytest.raises(FloatingPointError, match="at step 2"):
        fit(_fit_cfg(), "act", TINY, tmp_path / "run", triplets)
    assert last_checkpoint(tmp_path / "run").name == "000002"


@pytest.mark.slow
def test_rollouts_run_on_saved_checkpoints_and_reach_the_log(triplets, tmp_path):
    calls = []

    def rollouts(step, checkpoint):
        calls.append((step, checkpoint.name, (checkpoint / "pretrained_model" / "model.safetensors").is_file()))
        return {"rollout_success": step / 10}

    cfg = _fit_cfg(steps=6, save_every=5, rollout_every=2)
    summary = fit(cfg, "act", TINY, tmp_path / "run", triplets, rollouts=rollouts)
    # Every 2 steps before the last (stage=evaluate rolls the last out), each on a checkpoint of that step.
    assert calls == [(2, "000002", True), (4, "000004", True)]
    logged = [json.loads(line) for line in (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()]
    assert [r["rollout_success"] for r in logged if "rollout_success" in r] == [0.2, 0.4]
    assert summary["steps"] == 6


@pytest.mark.slow
@pytest.mark.parametrize(("amp", "autocast"), [("auto", False), ("bf16", True)])
def test_cpu_fit_autocasts_to_bf16_only_when_asked(triplets, tmp_path, monkeypatch, amp, autocast):
    from models.act.modeling_act import ActPolicy

    original = ActPolicy.forward
    seen = []

    def recording(self, batch, step):
        bf16 = torch.is_autocast_enabled("cpu") and torch.get_autocast_dtype("cpu") == torch.bfloat16
        seen.append((self.training, bf16))
        return original(self, batch, step)

    monkeypatch.setattr(ActPolicy, "forward", recording)
    summary = fit(_fit_cfg(amp=amp, device="cpu"), "act", TINY, tmp_path / "run", triplets)
    training = [bf16 for train, bf16 in seen if train]
    assert training == [autocast] * 4
    assert not any(bf16 for train, bf16 in seen if not train)  # validation runs in fp32 either way
    assert summary["final"]["step"] == 4 and torch.isfinite(torch.tensor(summary["final"]["loss"]))


def test_fp16_on_a_cpu_is_refused(triplets, tmp_path):
    with pytest.raises(ValueError, match="fit.amp=fp16 needs a GPU"):
        fit(_fit_cfg(amp="fp16", device="cpu"), "act", TINY, tmp_path / "run", triplets)


def test_resume_refuses_another_policy_shape(triplets, tmp_path):
    fit(_fit_cfg(steps=2), "act", TINY, tmp_path / "run", triplets)
    from models.checkpoint_files import CheckpointError

    with pytest.raises(CheckpointError, match="dim_model: 32 -> 64"):
        fit(_fit_cfg(steps=4), "act", {**TINY, "dim_model": 64}, tmp_path / "run", triplets)


def test_dimension_mismatch_names_the_setting(triplets, tmp_path):
    with pytest.raises(ValueError, match=r"policy.state_dim=7 does not match the dataset's 4"):
        fit(_fit_cfg(), "act", {**TINY, "state_dim": 7}, tmp_path / "run", triplets)


@pytest.mark.slow
def test_wandb_logger_writes_an_offline_run(triplets, tmp_path, train_cli):
    proc = train_cli(
        "stage=fit",
        f"workdir={tmp_path}",
        "debug=true",
        "logger=wandb",
        f"fit.dataset={triplets}",
        *NO_LOCALISATION,
        "policy.text.mode=none",
        "policy.use_bca=false",
        "fit.steps=2",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = list((tmp_path / "fit" / "wandb").glob("offline-run-*"))
    assert len(runs) == 1 and any(runs[0].glob("*.wandb"))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ((), "policy.localization.enabled=true needs localisation targets"),
        (("policy.localization.enabled=false",), "policy.vision.position_teacher=0.5 needs the true object positions"),
    ],
)
@pytest.mark.slow
def test_privileged_training_without_segment_output_stops_with_one_line(
    triplets, tmp_path, train_cli, overrides, message
):
    args = ("stage=fit", f"workdir={tmp_path}", "policy=act", "debug=true", f"fit.dataset={triplets}", *overrides)
    proc = train_cli(*args)
    assert proc.returncode == 2, proc.stderr[-3000:]
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: {message}")
    assert not (tmp_path / "fit" / "checkpoints").exists()


def _hold_fit_lock(workdir: Path) -> subprocess.Popen:
    """Another process holding `workdir`'s fit (as a running fit does), until it is killed."""
    script = (
        "import sys, time; from pathlib import Path; from train.atomic import stage_lock\n"
        f"with stage_lock(Path({str(workdir)!r}), 'fit'):\n"
        "    print('held', flush=True); time.sleep(300)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "held"
    return proc


@pytest.mark.slow
def test_a_second_fit_on_a_busy_folder_is_refused_and_a_dead_holder_does_not_block(triplets, tmp_path, train_cli):
    args = ("stage=fit", f"workdir={tmp_path}", "policy=act", "debug=true", f"fit.dataset={triplets}", *NO_LOCALISATION)
    holder = _hold_fit_lock(tmp_path)
    try:
        refused = train_cli(*args)
    finally:
        holder.kill()  # SIGKILL: the lock file stays behind, as a crashed fit leaves it
        holder.wait()
    assert refused.returncode == 2  # a PipelineError: one line, no traceback
    lines = refused.stderr.strip().splitlines()
    assert len(lines) == 1 and f"another run is working on 'fit' in {tmp_path}" in lines[0], refused.stderr[-2000:]
    assert f"pid {holder.pid}" in lines[0]
    assert not (tmp_path / "fit" / "checkpoints").exists()  # refused before any work

    assert (tmp_path / ".fit.lock").is_file()
    resumed = train_cli(*args)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert last_checkpoint(tmp_path / "fit").name == "000006"
