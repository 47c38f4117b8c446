"""Training speed: our ACT (fit loop, frame cache) against LeRobot's ACT (its dataset, DataLoader and
processor pipeline), at the same size on the same LeRobotDataset, in one command.

    .venv/bin/python scripts/bench_train.py [--dataset DIR/collect] [--steps 30] [--batch 8] [--amp]

Same size = dim_model, heads, feed-forward width, encoder/decoder/VAE layers, chunk, image size, batch;
no text, no BCA, no pretrained backbone (random ResNet-18 in both). Both are timed end to end (data
loading + forward + backward + AdamW step) after `--warmup` untimed steps; prints samples/s of each,
the ratio, and our data-wait share of the step. Without --dataset it collects 6 pick_place episodes.
--amp also times ours under bf16 autocast (what `fit.amp=bf16` does; on a CPU, channels-last convolutions)
and prints its ratio to ours in fp32.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()

import torch  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402

SIZE = {
    "dim_model": 256,
    "n_heads": 8,
    "dim_feedforward": 1024,
    "n_encoder_layers": 2,
    "n_decoder_layers": 1,
    "n_vae_encoder_layers": 2,
    "chunk_size": 20,
}


def bench_ours(root: Path, repo_id: str, steps: int, warmup: int, batch: int, device: str, bf16: bool = False) -> dict:
    from data.training_set import TrainingSetConfig, collate, train_val_datasets
    from models.policy import make_policy

    data_cfg = TrainingSetConfig(chunk_size=SIZE["chunk_size"], views="full", val_fraction=0.0)
    train_set, _ = train_val_datasets(root, repo_id, data_cfg, seed=0)
    policy_cfg = {
        **SIZE,
        "n_action_steps": SIZE["chunk_size"],
        "cameras": list(train_set.camera_names),
        "state_dim": train_set.state_dim,
        "action_dim": train_set.action_dim,
        "image_size": list(train_set.image_shape[1:]),
        "text": {"mode": "none"},
        "use_bca": False,
    }
    policy = make_policy("act", policy_cfg, train_set.stats).to(device)
    groups = policy.parameter_groups()
    optimizer = torch.optim.AdamW(
        [{"params": groups["backbone"], "lr": 1e-5}, {"params": groups["other"]}], lr=1e-4, fused=device == "cuda"
    )
    loader = DataLoader(train_set, batch_size=batch, shuffle=True, drop_last=True, collate_fn=collate)

    def loss_of(b: dict) -> torch.Tensor:
        with torch.autocast(device_type=torch.device(device).type, dtype=torch.bfloat16, enabled=bf16):
            return policy(b, 0)[0]

    return _timed(policy, optimizer, loader, steps, warmup, device, loss_of)


def bench_lerobot(root: Path, repo_id: str, steps: int, warmup: int, batch: int, device: str, workers: int) -> dict:
    from lerobot.configs.types import FeatureType
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.act.processor_act import make_act_pre_post_processors
    from lerobot.utils.collate import lerobot_collate_fn
    from lerobot.utils.feature_utils import dataset_to_policy_features

    from data import keys

    probe = LeRobotDataset(repo_id, root=root)
    features = dataset_to_policy_features(probe.meta.features)
    cameras = [k for k in probe.meta.camera_keys if not k.endswith(("_masked", "_crop"))]
    inputs = {k: f for k, f in features.items() if k in (*cameras, keys.OBS_STATE)}
    outputs = {k: f for k, f in features.items() if f.type is FeatureType.ACTION}
    cfg = ACTConfig(
        input_features=inputs,
        output_features=outputs,
        n_action_steps=SIZE["chunk_size"],
        pretrained_backbone_weights=None,
        device=device,
        **SIZE,
    )
    policy = ACTPolicy(cfg).to(device)
    preprocess, _ = make_act_pre_post_processors(cfg, dataset_stats=probe.meta.stats)
    dataset = LeRobotDataset(
        repo_id, root=root, delta_timestamps={keys.ACTION: [i / probe.fps for i in range(SIZE["chunk_size"])]}
    )
    optimizer = torch.optim.AdamW(policy.get_optim_params(), lr=1e-4)
    # As lerobot-train does: its language-aware collate where the dataset has language columns.
    collate_fn = lerobot_collate_fn if dataset.meta.has_language_columns else None
    loader = DataLoader(
        dataset,
        batch_size=batch,
        shuffle=True,
        drop_last=True,
        collate_fn=collate_fn,
        num_workers=workers,
        persistent_workers=workers > 0,
    )
    return _timed(policy, optimizer, loader, steps, warmup, device, lambda b: policy.forward(preprocess(b))[0])


def _timed(policy, optimizer, loader, steps: int, warmup: int, device: str, loss_of) -> dict:
    policy.train()
    batches = iter(loader)
    wait = total = 0.0
    samples = 0
    for step in range(warmup + steps):
        start = time.perf_counter()
        try:
            batch = next(batches)
        except StopIteration:
            batches = iter(loader)
            batch = next(batches)
        fetched = time.perf_counter()
        batch = {k: v.to(device) if torch.is_tensor(v) else v for k, v in batch.items()}
        loss = loss_of(batch)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if device == "cuda":
            torch.cuda.synchronize()
        if step >= warmup:
            wait += fetched - start
            total += time.perf_counter() - start
            samples += len(batch["observation.state"])
    params = sum(p.numel() for p in policy.parameters())
    return {"samples_per_s": samples / total, "data_wait": wait / total, "params": params}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", type=Path, default=None)
    parser.add_argument("--repo-id", default="local/tabletop")
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    # LeRobot decodes video per sample; DataLoader workers are how its users hide that (lerobot-train: 4).
    parser.add_argument("--lerobot-workers", type=int, default=2)
    parser.add_argument("--amp", action="store_true", help="also time ours under bf16 autocast")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.dataset
        if root is None:
            from data.collect import collect_demonstrations
            from train.config import CollectConfig, EnvConfig

            root = Path(tmp) / "collect"
            collect_demonstrations(root, CollectConfig(episodes=6, contact_sheet=False), EnvConfig(), seed=0)
        torch.manual_seed(0)
        theirs = bench_lerobot(
            root, args.repo_id, args.steps, args.warmup, args.batch, args.device, args.lerobot_workers
        )
        torch.manual_seed(0)
        ours = bench_ours(root, args.repo_id, args.steps, args.warmup, args.batch, args.device)
        if args.amp:
            torch.manual_seed(0)
            ours_bf16 = bench_ours(root, args.repo_id, args.steps, args.warmup, args.batch, args.device, bf16=True)
    name = torch.cuda.get_device_name() if args.device == "cuda" else f"{os.cpu_count()} CPUs"
    print()
    print(
        f"machine: {name}, torch threads {torch.get_num_threads()}; batch {args.batch}, {args.steps} timed steps, "
        f"size {SIZE}"
    )
    print(
        f"LeRobot ACT ({args.lerobot_workers} loader workers): {theirs['samples_per_s']:8.1f} samples/s "
        f"({theirs['params'] / 1e6:.1f}M params), "
        f"data wait {100 * theirs['data_wait']:.1f}% of the step"
    )
    print(
        f"our ACT (frame cache, no workers): {ours['samples_per_s']:8.1f} samples/s "
        f"({ours['params'] / 1e6:.1f}M params), "
        f"data wait {100 * ours['data_wait']:.1f}% of the step"
    )
    print(f"ratio ours / LeRobot: {ours['samples_per_s'] / theirs['samples_per_s']:.2f}x")
    if args.amp:
        print(f"our ACT, bf16 autocast:           {ours_bf16['samples_per_s']:8.1f} samples/s")
        print(f"ratio ours bf16 / ours fp32: {ours_bf16['samples_per_s'] / ours['samples_per_s']:.2f}x")


if __name__ == "__main__":
    main()
