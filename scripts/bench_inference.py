"""Inference-wrapper overhead: what `InferencePolicy.__call__` costs on top of the policy's forward pass.

    .venv/bin/python scripts/bench_inference.py [--steps 200] [--sizes tiny,demo] [--device cpu] [--threads 1]

For each ACT size (tiny = the test policy; demo = configs/policy/act.yaml's CPU-demo size, two 96×128 cameras,
without text) it times `predict_action_chunk` alone on a ready batch, then runs `--steps` wrapper calls per
execution mode on fake observations and splits each call into the policy's time (predict_action_chunk plus the
copy of its output to the host, as the wrapper measures it) and the rest (checks, batching, chunk logic,
switching). Columns: forward alone (median), forward inside the loop (median over the calls that predicted),
median call time, mean wrapper time per call, and overhead = total wrapper time / (predictions × median forward),
i.e. the wrapper's share of the policy's forward time over the loop. naive predicts once per n_action_steps
calls, align/shift somewhat more often (they start later in a chunk), ensemble every call.

    .venv/bin/python scripts/bench_inference.py --export checkpoints/act [--reps 20] [--threads 1]

instead times an export's `predict_action_chunk` as `InferencePolicy.from_pretrained` loads it (DoRA adapters merged
into the base weights, each instruction's text features cached), against the same export with the adapters kept
(`merge_adapters=False`, no cache) and merged without the cache, in one process, and prints the speed-ups and the
largest difference between the actions.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from data.keys import ACTION, OBS_STATE, TASK, image_key  # noqa: E402
from models.inference import EXECUTIONS, InferencePolicy  # noqa: E402
from models.policy import make_policy  # noqa: E402
from models.tiny import TINY_ACT  # noqa: E402

NO_TEXT = {"text": {"mode": "none"}, "use_bca": False, "dropout": 0.0}
SIZES = {
    "tiny": {"cameras": ["top"], "image_size": [32, 32], **TINY_ACT},
    # configs/policy/act.yaml (the CPU demo) at the env's default 96×128 resolution, both cameras.
    "demo": {
        "cameras": ["top", "wrist"],
        "image_size": [96, 128],
        "chunk_size": 20,
        "n_action_steps": 10,
        "dim_model": 256,
        "n_heads": 8,
        "dim_feedforward": 1024,
        "n_encoder_layers": 2,
        "n_decoder_layers": 1,
        "n_vae_encoder_layers": 2,
        "latent_dim": 32,
    },
}
STATS = {OBS_STATE: {"mean": [0.0] * 4, "std": [1.0] * 4}, ACTION: {"mean": [0.0] * 4, "std": [1.0] * 4}}


def fake_observations(cfg: dict, n: int, seed: int = 0) -> list[dict[str, np.ndarray]]:
    """n raw observations (dataset keys, HWC uint8 images, (4,) float32 state moving along a line)."""
    rng = np.random.default_rng(seed)
    h, w = cfg["image_size"]
    out = []
    for t in range(n):
        o = {image_key(c): rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for c in cfg["cameras"]}
        o[OBS_STATE] = np.array([0.01 * t, 0.0, 0.1, 0.0], np.float32)
        out.append(o)
    return out


def ready_batch(cfg: dict, device: torch.device, task: str = "") -> dict:
    """A (1, ...) policy batch already on the device: one fake observation, state zeros of cfg["state_dim"]."""
    o = fake_observations(cfg, 1)[0]
    batch = {image_key(c): torch.from_numpy(o[image_key(c)]).permute(2, 0, 1)[None].to(device) for c in cfg["cameras"]}
    batch[OBS_STATE] = torch.zeros(1, cfg["state_dim"], device=device)
    batch[TASK] = [task]
    return batch


def time_forward(policy, batch: dict, reps: int) -> float:
    """Median seconds of predict_action_chunk on a ready batch (see `ready_batch`)."""
    times = []
    for i in range(reps + 3):
        t0 = time.perf_counter()
        out = policy.predict_action_chunk(batch)
        out["action"].cpu()
        if i >= 3:  # the first calls pay for allocator / thread-pool warm-up
            times.append(time.perf_counter() - t0)
    return float(np.median(times))


def bench_mode(policy, cfg: dict, execution: str, steps: int, device: torch.device) -> dict:
    wrapper = InferencePolicy(policy, device=device, execution=execution)
    observations = fake_observations(cfg, 16)
    for o in observations[:3]:  # warm-up
        wrapper(o)
    wrapper.reset()
    calls, forwards, wrapper_s = [], [], []
    for t in range(steps):
        o = observations[t % len(observations)]
        t0 = time.perf_counter()
        wrapper(o)
        calls.append(time.perf_counter() - t0)
        policy_s = wrapper.last_info["policy_latency_s"]
        wrapper_s.append(calls[-1] - policy_s)
        if wrapper.last_info["replanned"]:
            forwards.append(policy_s)
    # Medians: the machine is shared, and one slow forward pass should not move the share.
    fwd = float(np.median(forwards))
    return {
        "predicts": wrapper.n_predictions,
        "fwd": fwd,
        "call": float(np.median(calls)),
        "wrapper": float(np.mean(wrapper_s)),
        "share": float(np.sum(wrapper_s)) / (wrapper.n_predictions * fwd),
    }


def bench_export(path: str, reps: int, device: torch.device) -> None:
    """One export as `InferencePolicy.from_pretrained` loads it (DoRA merged, instruction features cached) against
    the same export without those: median forward time of each, the speed-up, the largest action difference."""
    from models.common.text import cache_text_outputs

    variants = {"adapters": (False, False), "merged": (True, False), "merged + text cache": (True, True)}
    timed = {}
    for name, (merge, cache) in variants.items():
        policy = InferencePolicy.from_pretrained(path, device=device, merge_adapters=merge).policy
        cache_text_outputs(policy, enabled=cache)
        c = policy.config
        cfg = {"cameras": list(c.cameras), "image_size": list(c.image_size), "state_dim": c.state_dim}
        batch = ready_batch(cfg, device, "grasp the red cube")
        seconds = time_forward(policy, batch, reps)
        timed[name] = (seconds, policy.predict_action_chunk(batch)["action"].cpu())
    base_s, base_action = timed["adapters"]
    print(f"{path}: forward pass (median of {reps}), largest action difference to the first row")
    for name, (seconds, action) in timed.items():
        gap = float((action - base_action).abs().max())
        print(f"  {name:<20} {seconds * 1e3:7.1f} ms  {base_s / seconds:5.2f}x  {gap:.2e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--sizes", default="tiny,demo", help=f"comma-separated subset of {sorted(SIZES)}")
    parser.add_argument("--reps", type=int, default=20, help="forward-pass repetitions for the standalone timing")
    parser.add_argument("--device", default="cpu")
    # One thread by default: on a shared 2-core machine, 2 OpenMP threads make a forward pass swing from 12 ms to
    # 600 ms whenever another process holds a core, which says nothing about the wrapper. 0 = torch's default.
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--export", help="an export folder: time it as loaded vs not (see the docstring)")
    args = parser.parse_args()
    device = torch.device(args.device)
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    if args.export:
        print(f"torch {torch.__version__}, device {device}, threads {torch.get_num_threads()}, reps {args.reps}")
        bench_export(args.export, args.reps, device)
        return

    print(f"torch {torch.__version__}, device {device}, threads {torch.get_num_threads()}, steps {args.steps}")
    header = (
        f"{'size':<5} {'mode':<9} {'predicts':>8} {'fwd alone ms':>12} {'fwd in loop ms':>14} "
        f"{'call ms/step':>12} {'wrapper us/step':>15} {'overhead % of fwd':>17}"
    )
    print(header)
    print("-" * len(header))
    for size in args.sizes.split(","):
        cfg = {**SIZES[size], **NO_TEXT, "state_dim": 4, "action_dim": 4}
        policy = make_policy("act", cfg, STATS).to(device).eval()
        fwd = time_forward(policy, ready_batch(cfg, device), args.reps)
        for execution in EXECUTIONS:
            r = bench_mode(policy, cfg, execution, args.steps, device)
            print(
                f"{size:<5} {execution:<9} {r['predicts']:>8} {fwd * 1e3:>12.2f} {r['fwd'] * 1e3:>14.2f} "
                f"{r['call'] * 1e3:>12.3f} {r['wrapper'] * 1e6:>15.1f} {100 * r['share']:>17.2f}"
            )


if __name__ == "__main__":
    main()
