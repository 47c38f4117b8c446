"""The first-chunk diagnostic: exact for a policy that is the expert, and end to end on an exported fit."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from data.collect.demonstrations import CollectConfig, collect_demonstrations, make_env
from data.segment import SegmentConfig, segment_dataset
from data.sim.config import EnvConfig
from data.sim.expert import ScriptedExpert
from data.triplets.build import TripletsConfig, build_triplets
from evaluation.diagnose import collected_env, compare_first_chunk, first_chunk_check, layout_seeds
from models.export import export_policy
from models.tiny import FROM_DATASET, TINY_ACT
from train.checkpoint import last_checkpoint
from train.loop import FitConfig, fit

ROOT = Path(__file__).resolve().parents[2]


class ExpertAsPolicy:
    """A 'policy' whose chunk is the noiseless expert's first k actions on its own copy of the layout."""

    def __init__(self, env_seed: int, k: int = 8):
        self.env, self.env_seed, self.k = make_env(EnvConfig(), "pick_place", "clean"), env_seed, k

    def reset(self, plan):
        self.plan = plan

    def predict_chunk(self, obs):
        self.env.reset(seed=self.env_seed)
        expert = ScriptedExpert(self.env, rng=np.random.default_rng(0), noise=0.0)
        expert.reset()
        actions = []
        for _ in range(self.k):
            actions.append(expert.act()[0])
            self.env.step(actions[-1])
        return np.asarray(actions, dtype=np.float32), np.ones(self.k, np.float32)


def test_the_expert_itself_scores_zero_error_and_the_same_heading():
    env = make_env(EnvConfig(), "pick_place", "clean")
    double = ExpertAsPolicy(123)
    try:
        error, cosine = compare_first_chunk(env, double, 123)
        assert error.shape == (8,) and error.max() < 1e-5 and cosine == pytest.approx(1.0, abs=1e-4)
        # Another layout's expert heads elsewhere: the check is not blind to where the chunk goes.
        error, cosine = compare_first_chunk(env, ExpertAsPolicy(7), 123)
        assert error[-1] > 0.02 and cosine < 0.99
    finally:
        env.close()
        double.env.close()


@pytest.mark.slow
def test_script_reports_training_held_out_and_evaluation_layouts(triplets, tmp_path):
    run = tmp_path / "run"
    cfg = FitConfig(repo_id="local/tabletop", steps=1, batch_size=2, val_every=10, warmup_steps=1, logger="none")
    tiny = {**TINY_ACT, **FROM_DATASET, "text": {"mode": "none"}}
    fit(cfg, "act", tiny, run / "fit", triplets)
    (run / "fit" / "settings.json").write_text(json.dumps({"dataset": str(triplets)}))
    export_policy(last_checkpoint(run / "fit"), run / "export", {"name": "demo"})
    done = subprocess.run(
        [sys.executable, "scripts/diagnose_layouts.py", str(run), "--layouts", "2"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads((run / "diagnose_first_chunk.json").read_text())
    summary = json.loads((run / "fit" / "summary.json").read_text())
    assert result["training"]["layouts"] == min(2, len(summary["train_episodes"]))
    assert result["held-out"]["layouts"] == min(2, len(summary["val_episodes"]))
    assert result["evaluation"]["layouts"] == 2
    for stats in result.values():
        if stats["layouts"]:
            assert stats["xy_error_mean_m"] >= 0 and -1 <= stats["heading_cos"] <= 1
    # The training layouts are the collected episodes the fit trained on, by their recorded seeds.
    sidecar = [json.loads(line) for line in (triplets.parent / "collect/meta/tabletop/episodes.jsonl").open()]
    seeds = layout_seeds(triplets.parent / "collect", run / "fit", 2, 0, 10_000)
    assert seeds["training"] == [sidecar[i]["seed"] for i in summary["train_episodes"][:2]]
    with pytest.raises(ValueError, match="summary.json does not exist"):
        layout_seeds(triplets.parent / "collect", tmp_path, 2, 0, 10_000)


def test_layouts_are_replayed_in_the_env_the_demonstrations_were_collected_in(tmp_path):
    # Not the default env: a policy trained at 48x64 on one camera among 1 distractor is diagnosed in that env.
    env_cfg = EnvConfig(height=48, width=64, cameras=["top"], n_distractors=1)
    collect_demonstrations(
        tmp_path / "collect", CollectConfig(episodes=2, workers=0, contact_sheet=False), env_cfg, seed=3
    )
    assert collected_env(tmp_path / "collect") == (env_cfg, "pick_place")
    segment_dataset(tmp_path / "segment", SegmentConfig(), tmp_path / "collect")
    build_triplets(tmp_path / "triplets", TripletsConfig(views_as_episodes=False, preview=False), tmp_path / "segment")
    cfg = FitConfig(repo_id="local/tabletop", steps=1, batch_size=2, val_every=10, warmup_steps=1, logger="none")
    fit(cfg, "act", {**TINY_ACT, **FROM_DATASET, "text": {"mode": "none"}}, tmp_path / "fit", tmp_path / "triplets")
    export = export_policy(last_checkpoint(tmp_path / "fit"), tmp_path / "export", {"name": "small"})
    result = first_chunk_check(export, tmp_path / "collect", tmp_path / "fit", layouts=1)
    assert result["evaluation"]["layouts"] == 1 and result["training"]["layouts"] == 1
    # The default env would render observations this policy cannot take (and other scenes for the same seeds).
    with pytest.raises(ValueError, match=r"expected shape \(48, 64, 3\)"):
        first_chunk_check(export, tmp_path / "collect", tmp_path / "fit", EnvConfig(), layouts=1)
    with pytest.raises(ValueError, match="not a tabletop collect folder"):
        collected_env(tmp_path / "fit")
