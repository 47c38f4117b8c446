"""Where one π training step and one π inference chunk spend their time on this CPU (issue 28), beside the focus ACT.

    .venv/bin/python scripts/bench_pi_profile.py [--dataset DIR/collect --segments DIR/segment] [--batch 32]
        [--steps 5] [--draws 1,4] [--layers 3] [--fusion late/frozen,late/dora] [--threads 0]

The policy is table 0's π row (configs/experiment/ladder_pi.yaml: policy=pi with the focus backbone as the prefix's
vision tower and localisation supervision), on real `stage=fit` batches (train.loop's dataset: sub-tasks, focus
targets) from 6 collected and segmented pick_place episodes unless --dataset is given. Medians over --steps steps
after two warm-up steps.

Forward: wall time per part from module hooks: the focus backbone, the language model (which reads the image
tokens, the state token and the instruction together, so its output cannot be cached per instruction), the rest
of the prefix (tokenizer, embeddings, state projection), the action expert, and the losses (flow, mask, localisation).
Backward: one step each with the prefix's output detached (the expert's backward only) and with the focus
backbone's output detached (expert + language model), against the whole backward; the differences are each part's
share. That changes what is trained, not what the parts cost. Optimizer: AdamW's step.
Then training samples/s for each `flow.draws_per_sample` (flow times per prefix), each `language.num_layers`
(the language model cut to its first layers) and each `language.fusion` / `language.mode` pair (late: the language
model reads the instruction alone; frozen, once per instruction for the run), the focus ACT's
(configs/policy/act.yaml) on the same batches, and the ratios; and one inference chunk: the prefix once, the Euler
steps, the mask read.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()

import numpy as np  # noqa: E402
import torch  # noqa: E402

from evaluation.results import machine_description  # noqa: E402
from scripts.bench_utils import median_seconds, small_segmented_dataset  # noqa: E402
from train.config import compose_policy  # noqa: E402

PI_TABLE0 = ["+experiment=ladder_pi"]  # table 0's π row: its policy settings, as that cell trained them


def fit_batches(root: Path, segments: Path, repo_id: str, batch: int, n: int, chunk_size: int):
    """`n` training batches as stage=fit draws them, and the training set (for its stats and shapes)."""
    from data.training.dataset import collate, train_val_datasets
    from train.fit_config import FitConfig

    cfg = FitConfig(repo_id=repo_id)
    cfg.data.val_fraction = 0.0
    cfg.data.chunk_size = chunk_size
    train_set, _ = train_val_datasets(root, repo_id, cfg.data, seed=0, segments=segments)
    rng = np.random.default_rng(0)
    batches = [collate([train_set[int(i)] for i in rng.integers(0, len(train_set), batch)]) for _ in range(n)]
    return batches, train_set


def build(name: str, config: dict, train_set):
    from models.policy import make_policy
    from train.loop import _fill_policy_config

    torch.manual_seed(0)
    policy = make_policy(name, _fill_policy_config(dict(config), train_set), train_set.stats)
    opt = torch.optim.AdamW([p for p in policy.parameters() if p.requires_grad], lr=1e-4)
    return policy.train(), opt


class Timer:
    """Forward wall time of modules (pre / post hooks), summed per step under a name."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self._start: dict[str, float] = {}

    def watch(self, name: str, module: torch.nn.Module) -> None:
        module.register_forward_pre_hook(lambda m, a: self._start.__setitem__(name, time.perf_counter()))
        module.register_forward_hook(lambda m, a, o: self._add(name))

    def _add(self, name: str) -> None:
        self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - self._start.pop(name)


def _detached(x):
    if torch.is_tensor(x):
        return x.detach()
    if isinstance(x, dict):  # the focus backbone's aux (heat maps for the localisation losses)
        x.update({k: _detached(v) for k, v in x.items()})
        return x
    return tuple(_detached(v) for v in x) if isinstance(x, tuple) else x


def detach_outputs(*modules: torch.nn.Module) -> Callable[[], None]:
    """Detach the modules' outputs (tensors, tuples and dicts of them) until the returned function is called."""
    handles = [m.register_forward_hook(lambda m, args, out: _detached(out)) for m in modules]
    return lambda: [h.remove() for h in handles]


def step_parts(policy, opt, batch) -> dict[str, float]:
    """One step: forward, backward, optimizer seconds."""
    t0 = time.perf_counter()
    loss, _ = policy(batch, 0)
    t1 = time.perf_counter()
    opt.zero_grad(set_to_none=True)
    loss.backward()
    t2 = time.perf_counter()
    opt.step()
    return {"forward": t1 - t0, "backward": t2 - t1, "optimizer": time.perf_counter() - t2}


def median_parts(policy, opt, batches, timer: Timer | None = None) -> dict[str, float]:
    rows = []
    for i, batch in enumerate(batches):
        if timer is not None:
            timer.seconds = {}
        parts = step_parts(policy, opt, batch)
        if timer is not None:
            parts.update(timer.seconds)
        if i >= 2:  # warm-up: allocator, thread pool
            rows.append(parts)
    return {k: float(np.median([r[k] for r in rows])) for k in rows[0]}


def profile_training(policy, opt, batches) -> dict[str, float]:
    m = policy.model
    timer = Timer()
    for name, module in (("vision", m.prefix.vision), ("language", m.prefix.language), ("prefix", m.prefix),
                         ("expert", m.expert)):  # fmt: skip
        timer.watch(name, module)
    whole = median_parts(policy, opt, batches, timer)
    # The focus backbone's heat maps reach the localisation losses past the prefix's output: detach both.
    undo = detach_outputs(m.prefix, m.prefix.vision)
    expert_only = median_parts(policy, opt, batches)["backward"]
    undo()
    undo = detach_outputs(m.prefix.vision)
    without_vision = median_parts(policy, opt, batches)["backward"]
    undo()
    return {
        "forward: focus backbone": whole["vision"],
        "forward: language model": whole["language"],
        "forward: rest of the prefix": whole["prefix"] - whole["vision"] - whole["language"],
        "forward: action expert": whole["expert"],
        "forward: losses (flow, mask, localisation)": whole["forward"] - whole["prefix"] - whole["expert"],
        "backward: action expert": expert_only,
        "backward: language model": without_vision - expert_only,
        "backward: focus backbone": whole["backward"] - without_vision,
        "optimizer": whole["optimizer"],
        "step": whole["forward"] + whole["backward"] + whole["optimizer"],
    }


@torch.no_grad()
def profile_inference(policy, batch, reps: int) -> dict[str, float]:
    from models.pi.flow import euler

    policy.eval()
    m, c = policy.model, policy.config
    obs = {k: (v[:1] if torch.is_tensor(v) else v[:1]) for k, v in batch.items()}
    images, state, texts, _ = policy._inputs(obs)
    cache = m.expert.cache(*m.prefix(images, state, texts))
    noise = torch.randn(1, c.chunk_size, c.max_action_dim)
    t_min = torch.full((1,), c.flow.time_min)

    def velocity(x, t):
        return m.expert(x, t, cache)[0]

    parts = {
        "prefix + keys / values": lambda: m.expert.cache(*m.prefix(images, state, texts)),
        f"{c.flow.num_steps} Euler steps": lambda: euler(lambda x, t: velocity(x, t), noise, c.flow.num_steps),
        "mask read": lambda: m.expert(noise, t_min, cache),
        "predict_action_chunk": lambda: policy.predict_action_chunk(obs),
    }
    out = {name: median_seconds(fn, reps) for name, fn in parts.items()}
    policy.train()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", type=Path, default=None)
    parser.add_argument("--segments", type=Path, default=None, help="stage=segment's output for --dataset")
    parser.add_argument("--repo-id", default="local/tabletop")
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--steps", type=int, default=5, help="timed steps (after 2 warm-up steps)")
    parser.add_argument("--draws", default="1,4", help="flow.draws_per_sample values to time")
    parser.add_argument("--layers", default="3", help="language.num_layers values to time (the default: all)")
    parser.add_argument("--fusion", default="late/frozen,late/dora",
                        help="language.fusion/language.mode pairs to time (late: the language model reads the text "
                             "alone, a frozen one once per instruction)")  # fmt: skip
    parser.add_argument("--reps", type=int, default=10, help="inference repetitions")
    parser.add_argument("--threads", type=int, default=0, help="torch threads; 0 = torch's default")
    args = parser.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    pi_cfg, act_cfg = compose_policy(PI_TABLE0), compose_policy(["policy=act"])
    with tempfile.TemporaryDirectory() as tmp:
        root, segments = args.dataset, args.segments
        if root is None:
            root, segments = small_segmented_dataset(Path(tmp), args.repo_id)
        batches, train_set = fit_batches(root, segments, args.repo_id, args.batch, args.steps + 2,
                                         int(pi_cfg["chunk_size"]))  # fmt: skip
        pi, opt = build("pi", pi_cfg, train_set)
        profile = profile_training(pi, opt, batches)
        variants = {}
        for n in [int(s) for s in args.draws.split(",")]:
            policy, opt = build("pi", {**pi_cfg, "flow": {**pi_cfg["flow"], "draws_per_sample": n}}, train_set)
            variants[f"flow.draws_per_sample={n}"] = sum(median_parts(policy, opt, batches).values())
        language = [{"num_layers": int(n)} for n in args.layers.split(",") if n]
        pairs = [pair.split("/") for pair in args.fusion.split(",") if pair]
        language += [dict(zip(("fusion", "mode"), pair, strict=True)) for pair in pairs]
        for settings in language:
            policy, opt = build("pi", {**pi_cfg, "language": {**pi_cfg["language"], **settings}}, train_set)
            name = ", ".join(f"language.{k}={v}" for k, v in settings.items())
            variants[name] = sum(median_parts(policy, opt, batches).values())
        act, opt = build("act", act_cfg, train_set)
        act_step = sum(median_parts(act, opt, batches).values())
        inference = profile_inference(pi, batches[0], args.reps)

    b = args.batch
    print(f"\nmachine: {machine_description()}, torch threads {torch.get_num_threads()}; batch {b}, "
          f"median of {args.steps} steps")  # fmt: skip
    print(f"pi (table 0: focus backbone + localisation), {pi.model.prefix.max_prefix} prefix tokens at most")
    step = profile["step"]
    print(f"{'part of one training step':<44} {'ms':>8} {'share':>6}")
    for name, seconds in profile.items():
        print(f"{name:<44} {seconds * 1e3:>8.1f} {seconds / step:>6.0%}")
    print(f"\n{'training step':<48} {'ms per step':>11} {'samples/s':>9} {'/ table 0':>9}")
    base = step
    print(f"{'pi as table 0 trained it':<48} {base * 1e3:>11.1f} {b / base:>9.1f} {1.0:>9.2f}")
    for name, total in variants.items():
        print(f"{'pi, ' + name:<48} {total * 1e3:>11.1f} {b / total:>9.1f} {total / base:>9.2f}")
    print(f"{'focus ACT (policy=act)':<48} {act_step * 1e3:>11.1f} {b / act_step:>9.1f} {act_step / base:>9.2f}")
    print(f"pi / ACT samples/s (table 0's pi): {act_step / base:.2f}")
    print(f"\n{'one inference chunk (1 observation)':<36} {'ms':>8}")
    for name, seconds in inference.items():
        print(f"{name:<36} {seconds * 1e3:>8.1f}")


if __name__ == "__main__":
    main()
