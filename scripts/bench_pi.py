"""π-style policy speed: inference latency per chunk vs Euler steps, and training samples/s beside ACT.

    .venv/bin/python scripts/bench_pi.py [--steps 1,2,5,10,20] [--reps 10] [--batch 8] [--train-steps 6] [--threads 0]

Both policies are the CPU-demo configs as `python -m train policy=pi|act` composes them (configs/policy/*.yaml: pi =
tiny random SigLIP tower trained fully + pretrained MiniLM with DoRA + a 3-layer expert; act = ResNet-18 + MiniLM
with DoRA + BCA), on two 96×128 cameras, state and action of dimension 4, one instruction per sample.

Latency: median seconds of `predict_action_chunk` for one observation, per number of Euler steps; beside it the
competitor in the same process, a sampler that recomputes the prefix (vision tower + language model) at every
Euler step, as a flow policy without a prefix cache would, and the ratio of the two.
Training: samples/s of forward + backward + AdamW on a ready batch (no data loading), pi vs ACT, and the ratio.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import torch  # noqa: E402

from data.keys import ACTION, OBS_STATE, TASK, image_key  # noqa: E402
from models.pi.flow import euler  # noqa: E402
from models.policy import make_policy  # noqa: E402
from scripts.bench_utils import median_seconds  # noqa: E402

CAMERAS, IMAGE, DIM, CHUNK = ["top", "wrist"], [96, 128], 4, 20
STATS = {OBS_STATE: {"mean": [0.0] * DIM, "std": [1.0] * DIM}, ACTION: {"mean": [0.0] * DIM, "std": [1.0] * DIM}}


def demo_policy_config(name: str) -> dict:
    """configs/policy/<name>.yaml composed and resolved as the CLI does, with the bench's shapes filled in."""
    from train.config import compose_policy

    policy = compose_policy([f"policy={name}"])
    return {**policy, "cameras": CAMERAS, "image_size": IMAGE, "state_dim": DIM, "action_dim": DIM}


def batch(b: int, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    out = {image_key(c): torch.randint(0, 256, (b, 3, *IMAGE), dtype=torch.uint8, generator=g) for c in CAMERAS}
    out[OBS_STATE] = torch.randn(b, DIM, generator=g)
    out[ACTION] = torch.randn(b, CHUNK, DIM, generator=g)
    out["action_is_pad"] = torch.zeros(b, CHUNK, dtype=torch.bool)
    out["action_is_pad"][:, -3:] = True
    out[TASK] = ["place the red cube in the blue bowl"] * b
    return out


@torch.no_grad()
def sample_without_cache(policy, obs: dict) -> torch.Tensor:
    """The competitor: the same Euler integration and mask read, with the prefix recomputed for every expert call."""
    m, c = policy.model, policy.config
    images, state, texts, _ = policy._inputs(obs)
    noise = torch.randn(1, c.chunk_size, c.max_action_dim)

    def expert(x, t):
        return m.expert(x, t, m.expert.cache(*m.prefix(images, state, texts)))

    actions = euler(lambda x, t: expert(x, t)[0], noise, c.flow.num_steps)
    return expert(actions, torch.full((1,), c.flow.time_min))[1]


def train_samples_per_s(policy, b: int, steps: int) -> float:
    policy.train()
    opt = torch.optim.AdamW([p for p in policy.parameters() if p.requires_grad], lr=1e-4)
    data = batch(b, seed=1)

    def step():
        loss, _ = policy(data, 0)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    return b / median_seconds(step, steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", default="1,2,5,10,20", help="Euler step counts to time")
    parser.add_argument("--reps", type=int, default=10)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--train-steps", type=int, default=6)
    parser.add_argument("--threads", type=int, default=0, help="torch threads; 0 = torch's default")
    args = parser.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, cpu, threads {torch.get_num_threads()}")

    pi = make_policy("pi", demo_policy_config("pi"), STATS).eval()
    obs = {k: v[:1] if k != TASK else v[:1] for k, v in batch(1).items() if k not in (ACTION, "action_is_pad")}
    print(f"\npi inference, one observation, prefix of {pi.model.prefix.max_prefix} tokens at most")
    print(f"{'euler steps':>11} {'cached ms/chunk':>15} {'no cache ms/chunk':>17} {'no cache / cached':>17}")
    for n in [int(s) for s in args.steps.split(",")]:
        pi.config.flow.num_steps = n
        cached = median_seconds(lambda: pi.predict_action_chunk(obs), args.reps)
        naive = median_seconds(lambda: sample_without_cache(pi, obs), args.reps)
        print(f"{n:>11} {cached * 1e3:>15.1f} {naive * 1e3:>17.1f} {naive / cached:>17.2f}")
    pi.config.flow.num_steps = 10

    act = make_policy("act", demo_policy_config("act"), STATS)
    print(f"\ntraining, batch {args.batch}, forward + backward + AdamW (median of {args.train_steps} steps)")
    pi_sps = train_samples_per_s(pi, args.batch, args.train_steps)
    act_sps = train_samples_per_s(act, args.batch, args.train_steps)
    print(f"pi  {pi_sps:6.1f} samples/s  ({sum(p.numel() for p in pi.parameters() if p.requires_grad):,} trained)")
    print(f"act {act_sps:6.1f} samples/s  ({sum(p.numel() for p in act.parameters() if p.requires_grad):,} trained)")
    print(f"pi / act: {pi_sps / act_sps:.2f}")


if __name__ == "__main__":
    main()
