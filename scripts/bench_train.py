"""Training speed in `stage=fit`: the CPU demo's ACT (configs/policy/act.yaml: the focus backbone with localisation,
frozen MiniLM text, TSA, BCA, mask head) against the same ACT with ResNet-18, and LeRobot's ACT (its dataset,
DataLoader and processor pipeline) at the same transformer size, on the same LeRobotDataset, in one command.

    .venv/bin/python scripts/bench_train.py [--dataset DIR/collect --segments DIR/segment] [--steps 30] [--batch 32]

Ours run through `train.loop.fit` (the stage's own loop, data from the segment output: in-memory views, random
shift, focus targets) and report the loop's samples/s over the timed steps (the first `--warmup` steps excluded);
LeRobot's is timed end to end (data loading + forward + backward + AdamW step), no text, no pretrained backbone.
Prints samples/s of each and the ratios. Without --dataset it collects and segments 6 pick_place episodes.
--amp also times ours under bf16 autocast (`fit.amp=bf16`) and prints its ratio to fp32. --augment also times ours
with every per-sample augmentation (`fit.data.augment.ops`, each on half the samples, data/triplets/sample_augment.py)
and prints its ratio to none.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()
ROOT = Path(__file__).resolve().parents[1]

import torch  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402

from evaluation.results import machine_description  # noqa: E402
from scripts.bench_utils import small_segmented_dataset  # noqa: E402


def demo_policy() -> dict:
    """configs/policy/act.yaml, resolved (the CPU demo's ACT), without its `name`."""
    from omegaconf import OmegaConf

    from train.config import register_configs

    register_configs()
    cfg = OmegaConf.to_container(OmegaConf.load(ROOT / "configs" / "policy" / "act.yaml"), resolve=True)
    cfg.pop("name")
    return cfg


def transformer_size(policy: dict) -> dict:
    keys = ("dim_model", "n_heads", "dim_feedforward", "n_encoder_layers", "n_decoder_layers", "n_vae_encoder_layers")
    return {**{k: policy[k] for k in keys}, "chunk_size": policy["chunk_size"], "use_vae": policy["use_vae"]}


def bench_fit(root: Path, repo_id: str, segments: Path | None, policy: dict, steps: int, warmup: int, batch: int,
              device: str, bf16: bool = False, augment: list[str] | None = None) -> dict:
    """samples/s of `train.loop.fit` over `steps` steps after `warmup` (two runs: warmup, warmup + steps)."""
    from train.loop import FitConfig, fit

    def run(n: int) -> dict:
        with tempfile.TemporaryDirectory() as out:
            cfg = FitConfig(repo_id=repo_id, steps=n, batch_size=batch, warmup_steps=1, save_every=10**9,
                            val_every=10**9, logger="none", device=device, amp="bf16" if bf16 else "none")
            cfg.data.val_fraction = 0.0
            cfg.data.augment.ops = list(augment or [])
            torch.manual_seed(0)
            return fit(cfg, "act", policy, Path(out), root, seed=0, segments=segments)

    short, long = run(warmup), run(warmup + steps)
    seconds = long["step_time_s"] - short["step_time_s"]
    return {"samples_per_s": steps * batch / seconds, "seconds": seconds}


def bench_lerobot(
    root: Path, repo_id: str, size: dict, steps: int, warmup: int, batch: int, device: str, workers: int
) -> dict:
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
        n_action_steps=size["chunk_size"],
        pretrained_backbone_weights=None,
        device=device,
        **size,
    )
    policy = ACTPolicy(cfg).to(device)
    preprocess, _ = make_act_pre_post_processors(cfg, dataset_stats=probe.meta.stats)
    dataset = LeRobotDataset(
        repo_id, root=root, delta_timestamps={keys.ACTION: [i / probe.fps for i in range(size["chunk_size"])]}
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
    parser.add_argument("--segments", type=Path, default=None, help="stage=segment's output for --dataset")
    parser.add_argument("--repo-id", default="local/tabletop")
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    # LeRobot decodes video per sample; DataLoader workers are how its users hide that (lerobot-train: 4).
    parser.add_argument("--lerobot-workers", type=int, default=2)
    parser.add_argument("--amp", action="store_true", help="also time ours under bf16 autocast")
    parser.add_argument("--augment", action="store_true", help="also time ours with every per-sample augmentation")
    args = parser.parse_args()
    policy = demo_policy()
    resnet = {**policy, "vision": {**policy["vision"], "backbone": "resnet18"}, "localization": {"enabled": False}}
    size = transformer_size(policy)
    with tempfile.TemporaryDirectory() as tmp:
        root, segments = args.dataset, args.segments
        if root is None:
            root, segments = small_segmented_dataset(Path(tmp), args.repo_id)
        timing = (args.steps, args.warmup, args.batch, args.device)
        torch.manual_seed(0)
        theirs = bench_lerobot(root, args.repo_id, size, *timing, args.lerobot_workers)
        focus = bench_fit(root, args.repo_id, segments, policy, *timing)
        r18 = bench_fit(root, args.repo_id, segments, resnet, *timing)
        if args.amp:
            focus_bf16 = bench_fit(root, args.repo_id, segments, policy, *timing, bf16=True)
        if args.augment:
            from data.triplets.sample_augment import AUGMENT_OPS

            focus_aug = bench_fit(root, args.repo_id, segments, policy, *timing, augment=list(AUGMENT_OPS))
    cpu = machine_description()
    name = torch.cuda.get_device_name() if args.device == "cuda" else cpu
    print()
    print(f"machine: {name}, torch threads {torch.get_num_threads()}; batch {args.batch}, {args.steps} timed steps")
    print(f"transformer size (all three): {size}")
    print(f"LeRobot ACT, ResNet-18 ({args.lerobot_workers} loader workers): {theirs['samples_per_s']:8.1f} samples/s")
    print(f"our ACT, ResNet-18 (stage=fit):                  {r18['samples_per_s']:8.1f} samples/s")
    print(f"our CPU-demo ACT, focus backbone (stage=fit):    {focus['samples_per_s']:8.1f} samples/s")
    print(f"ratio focus / ResNet-18 (ours): {focus['samples_per_s'] / r18['samples_per_s']:.2f}x")
    print(f"ratio focus (ours) / LeRobot ACT: {focus['samples_per_s'] / theirs['samples_per_s']:.2f}x")
    if args.amp:
        print(f"our CPU-demo ACT, bf16 autocast:                 {focus_bf16['samples_per_s']:8.1f} samples/s")
        print(f"ratio bf16 / fp32: {focus_bf16['samples_per_s'] / focus['samples_per_s']:.2f}x")
    if args.augment:
        print(f"our CPU-demo ACT, every augmentation at 0.5:     {focus_aug['samples_per_s']:8.1f} samples/s")
        print(f"ratio augmented / not: {focus_aug['samples_per_s'] / focus['samples_per_s']:.2f}x")


if __name__ == "__main__":
    main()
