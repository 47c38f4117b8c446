"""`python -m train stage=<collect|segment|triplets|fit|export|evaluate|all> workdir=DIR ...`

Also the job function of Hydra multiruns (`-m`), locally or on Slurm through hydra-submitit-launcher
(`hydra/launcher=submitit_slurm`, or our preset `hydra/launcher=slurm`). Each job writes `status.json`
in its Hydra output folder (running -> completed | failed) and exits non-zero when it fails; a re-queued
job simply runs again and the stages resume from what the workdir holds (fit: its last checkpoint).
"""

from __future__ import annotations

import json
import os
import shlex
import sys
import time
import traceback
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from train.config import Config, register_configs

register_configs()


def _status(state: str, **extra) -> None:
    from hydra.core.hydra_config import HydraConfig

    folder = Path(HydraConfig.get().runtime.output_dir)
    folder.mkdir(parents=True, exist_ok=True)
    record = {"status": state, "time": time.time(), "overrides": list(HydraConfig.get().overrides.task), **extra}
    (folder / "status.json").write_text(json.dumps(record, indent=2))


def _keep_freed_memory() -> None:
    """Let glibc keep freed blocks up to 32 MB for reuse instead of unmapping them (its default for blocks of a few MB,
    the size of our activations): every training step then faulted its activations' pages back in and zeroed them.
    A synthetic focus-ACT training step (batch 32, two 96 x 128 cameras, 1 thread, 30 steps, AMD EPYC) spent 8 % of
    its time in the kernel that way; with this, none, and it ran 2.69 steps/s against 2.39. No effect beyond glibc."""
    import ctypes
    import ctypes.util

    if not sys.platform.startswith("linux"):
        return
    name = ctypes.util.find_library("c")
    if not name:
        return
    libc = ctypes.CDLL(name)
    if not hasattr(libc, "mallopt"):  # musl and other C libraries
        return
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's malloc.h
    libc.mallopt(m_mmap_threshold, 32 << 20)  # the largest glibc accepts on 64-bit
    libc.mallopt(m_trim_threshold, 1 << 30)


def _distributed_env_from_submitit() -> None:
    """Under submitit with several tasks, give torch.distributed its RANK/WORLD_SIZE/MASTER_* variables."""
    if "SUBMITIT_EXECUTOR" not in os.environ or "WORLD_SIZE" in os.environ:
        return
    import submitit

    if submitit.JobEnvironment().num_tasks > 1:
        submitit.helpers.TorchDistributedEnvironment().export(set_cuda_visible_devices=False)


@hydra.main(config_path="../configs", config_name="config", version_base="1.3")
def main(dict_cfg: DictConfig) -> None:
    OmegaConf.resolve(dict_cfg)
    cfg: Config = OmegaConf.to_object(dict_cfg)

    from data.errors import PipelineError
    from train.stages import run

    _keep_freed_memory()
    _distributed_env_from_submitit()
    if cfg.results.table and not cfg.results.command:
        # The command that reproduces this job (in a multirun: this job's own values), kept with its results.
        from hydra.core.hydra_config import HydraConfig

        overrides = " ".join(shlex.quote(o) for o in HydraConfig.get().overrides.task)
        cfg.results.command = f".venv/bin/python -m train {overrides}"
    _status("running", pid=os.getpid())
    try:
        outputs = run(cfg)
    except (PipelineError, FloatingPointError) as err:
        # Expected, user-fixable problems (data/errors.py; FloatingPointError: the loss diverged): one line, exit 2,
        # no traceback.
        _status("failed", error=str(err))
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except BaseException as err:
        _status("failed", error=f"{type(err).__name__}: {err}", traceback=traceback.format_exc())
        raise
    _status("completed", outputs=[str(o.path) for o in outputs])


if __name__ == "__main__":
    main()
