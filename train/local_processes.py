"""`fit.processes=N`: run a job as N data-parallel processes on this machine, each with its share of the cores.

torchrun does the same from the command line; this is for `python -m train` (the main job), which runs several
stages in one process. Whether it pays depends on the machine: the focus ACT's training step is many small
operations (GroupNorm, FiLM, 128-wide matmuls), where OpenMP's fork/join for a second thread can cost as much as the
work it splits. On one 2-core AMD EPYC two 1-thread processes trained at ~82 samples/s each against ~100 for one
2-thread process; on another (2026-12-18, 200 steps of the main job's fit) one 2-thread process ran at 140-150
samples/s and two 1-thread processes at 128-139, and each process loads its own copy of the training set. So it is
off by default (1); try it where a thread adds little (README, Benchmarks).

Each process gets RANK / WORLD_SIZE / MASTER_* like torchrun's, so `train.loop.init_distributed` is the same code
path; gloo on CPUs. A process that fails stops the others, and its exception is raised here as it was raised there
(so `python -m train` still prints a user-fixable error as one line).
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable
from typing import Any

import torch.multiprocessing as mp


def usable_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_local_processes(processes: int, job: Callable[[], Any]) -> None:
    """Run the picklable `job` in `processes` spawned processes (ranks 0..N-1) and wait for all of them."""
    threads = max(1, usable_cores() // processes)
    errors = mp.get_context("spawn").SimpleQueue()
    try:
        mp.start_processes(
            _rank_main,
            args=(processes, free_port(), threads, job, errors),
            nprocs=processes,
            join=True,
            start_method="spawn",
        )
    except mp.ProcessRaisedException as failed:
        if not errors.empty():
            raise errors.get() from failed
        raise


def _rank_main(rank: int, world: int, port: int, threads: int, job: Callable[[], Any], errors) -> None:
    import torch

    os.environ.update(
        MASTER_ADDR="127.0.0.1",
        MASTER_PORT=str(port),
        WORLD_SIZE=str(world),
        RANK=str(rank),
        LOCAL_RANK=str(rank),
        OMP_NUM_THREADS=str(threads),
    )
    torch.set_num_threads(threads)
    try:
        job()
    except BaseException as err:
        try:
            errors.put(err)
        except Exception:  # an exception that does not pickle: the traceback torch prints still says it
            pass
        raise
