"""`stage=evaluate`: the metric functions on hand-made numbers, and a tiny exported ACT rolled out end to end."""

import dataclasses
import json
import math
import shutil
from pathlib import Path

import av
import gymnasium
import numpy as np
import pytest
import torch

from data.collect.demonstrations import CollectConfig, collect_demonstrations, episode_seed
from data.errors import ConfigError
from data.sim.config import EnvConfig
from evaluation.config import METRICS, TRAJECTORY_PNG, EvalConfig, validate_eval
from evaluation.envs import episode_env_seed
from evaluation.metrics import squared_jerk, target_jumps, wilson_interval
from evaluation.run import evaluate_policy
from models.export import export_policy
from models.tiny import FROM_DATASET, TINY_ACT
from train.checkpoint import last_checkpoint
from train.config import Config
from train.loop import FitConfig, fit
from train.stages import run_evaluate

TINY = {**TINY_ACT, **FROM_DATASET, "text": {"mode": "none"}}
PRESET_KEYS = {
    "episodes",
    "successes",
    "success_rate",
    "success_ci95",
    "success_at_end_rate",
    "plan_done_rate",
    "subtask_success",
    "steps_to_success",
    "seconds_to_success",
    "episode_steps",
    "boundary_jump",
    "jerk",
    "latency_s",
    "forward_latency_s",
    "switches",
    "false_switches",
    "regrasps",
    "seeds",
    "video",
}
Z = 1.96


def _wilson_by_formula(k: int, n: int) -> tuple[float, float]:
    p = k / n
    centre = (p + Z**2 / (2 * n)) / (1 + Z**2 / n)
    half = Z / (1 + Z**2 / n) * math.sqrt(p * (1 - p) / n + Z**2 / (4 * n**2))
    return centre - half, centre + half


def test_default_presets_are_the_simulators():
    from data.sim.limits import SHIFT_PRESETS

    assert tuple(EvalConfig().presets) == SHIFT_PRESETS


# Published 95 % Wilson limits for n = 10 (4 decimals).
@pytest.mark.parametrize("k, expected", [(0, (0.0, 0.2775)), (10, (0.7225, 1.0)), (5, (0.2366, 0.7634))])
def test_wilson_interval_known_values(k, expected):
    lo, hi = wilson_interval(k, 10)
    assert lo == pytest.approx(expected[0], abs=5e-5) and hi == pytest.approx(expected[1], abs=5e-5)
    ref = _wilson_by_formula(k, 10)
    assert lo == pytest.approx(max(ref[0], 0.0), abs=1e-12) and hi == pytest.approx(min(ref[1], 1.0), abs=1e-12)


def test_wilson_interval_bad_input():
    for k, n in ((1, 0), (-1, 5), (6, 5)):
        with pytest.raises(ValueError, match="wilson_interval needs"):
            wilson_interval(k, n)
    assert wilson_interval(7, 20, z=0.0) == pytest.approx((0.35, 0.35))


def test_target_jumps_split_boundaries_from_chunk_interiors():
    # Two chunks of 3 steps moving +1 cm in x per step; the second starts 5 cm away (a boundary jump).
    actions = np.zeros((6, 4))
    actions[:, 0] = [0.00, 0.01, 0.02, 0.07, 0.08, 0.09]
    actions[:, 3] = [0, 1, 0, 1, 0, 1]  # the gripper is not a pose dim
    replanned = np.array([True, False, False, True, False, False])
    boundary, within = target_jumps(actions, replanned)
    np.testing.assert_allclose(boundary, [0.05])
    np.testing.assert_allclose(within, [0.01] * 4)
    # The first step's chunk start has no predecessor: not a jump.
    assert target_jumps(actions[:1], replanned[:1])[0].size == 0
    with pytest.raises(ValueError, match="actions must be"):
        target_jumps(actions, replanned[:3])


def test_squared_jerk_of_cubic_motion():
    fps = 10.0
    t = np.arange(12) / fps
    # x = t³ m: jerk 6 m/s³ exactly; y quadratic and z linear contribute nothing.
    positions = np.stack([t**3, 2 * t**2, 0.5 * t], axis=1)
    np.testing.assert_allclose(squared_jerk(positions, fps), np.full(9, 36.0), rtol=1e-9)
    # At twice the rate the same motion has the same jerk (the fps³ scaling).
    t2 = np.arange(12) / 20.0
    np.testing.assert_allclose(squared_jerk(np.stack([t2**3] * 3, axis=1), 20.0), np.full(9, 3 * 36.0), rtol=1e-9)
    assert squared_jerk(positions[:3], fps).size == 0


def test_evaluation_seeds_are_disjoint_from_collection_and_shared_by_presets():
    cfg = EvalConfig()
    collect = {int(episode_seed(0, a).generate_state(1)[0]) for a in range(200)}
    evaluate = {episode_env_seed(0, cfg.seed_offset + e) for e in range(100)}
    assert len(evaluate) == 100 and not collect & evaluate
    # The same rule as collect, on indices collect never reaches.
    assert episode_env_seed(0, 3) == int(episode_seed(0, 3).generate_state(1)[0])


@pytest.mark.parametrize(
    "change, message",
    [
        ({"episodes": 0}, "eval.episodes=0"),
        ({"presets": ["clean", "fog"]}, "eval.presets="),
        ({"presets": []}, "eval.presets="),
        ({"execution": "fast"}, "eval.execution='fast'"),
        ({"switching": "never"}, "eval.switching='never'"),
        ({"max_steps": 0}, "eval.max_steps=0"),
        ({"oracle_offset_m": -0.01}, "eval.oracle_offset_m=-0.01 must be >= 0"),
        ({"policy_opts": {"offset": 3}}, "eval.policy_opts sets"),
        ({"flow_steps": 0}, "eval.flow_steps=0 must be None"),
    ],
)
def test_validate_eval_names_the_setting(change, message):
    with pytest.raises(ConfigError, match=message):
        validate_eval(dataclasses.replace(EvalConfig(), **change))


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """A random-ish ACT (1 fit step on 1 expert episode, no text, mask head on) exported like stage=export."""
    base = tmp_path_factory.mktemp("evaluate")
    collect_demonstrations(
        base / "collect", CollectConfig(episodes=1, workers=0, contact_sheet=False), EnvConfig(), seed=2
    )
    cfg = FitConfig(
        repo_id="local/tabletop", steps=1, batch_size=2, save_every=1, val_every=10, warmup_steps=1, logger="none"
    )
    fit(cfg, "act", TINY, base / "fit", base / "collect")
    return export_policy(last_checkpoint(base / "fit"), base / "demo", {"name": "demo"})


# align, not the default ensemble: chunks with boundaries and interiors, so every jump metric has values.
SMALL = dict(episodes=2, presets=["clean", "all"], max_steps=25, videos=1, trajectory_steps=16, execution="align")


@pytest.fixture(scope="module")
def evaluated(exported, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("eval_out") / "evaluate"
    return evaluate_policy(exported, EvalConfig(**SMALL, workers=2), EnvConfig(), out, seed=0)


@pytest.mark.slow
def test_evaluate_policy_writes_every_metric(evaluated, exported):
    out = evaluated.parent
    metrics = json.loads(evaluated.read_text())
    assert metrics["checkpoint"] == str(exported.resolve()) and metrics["policy"] == "act"
    assert metrics["policy_config"]["chunk_size"] == 8 and metrics["eval"]["presets"] == ["clean", "all"]
    assert set(metrics["presets"]) == {"clean", "all"} and metrics["video_codec"] in ("libx264", "mpeg4")
    for preset, m in metrics["presets"].items():
        assert PRESET_KEYS <= set(m), f"{preset}: missing {PRESET_KEYS - set(m)}"
        assert m["episodes"] == 2 and 0.0 <= m["success_ci95"][0] <= m["success_rate"] <= m["success_ci95"][1]
        assert m["success_ci95"] == pytest.approx(list(wilson_interval(m["successes"], 2)))
        assert [s["kind"] for s in m["subtask_success"]] == ["grasp", "place"]
        assert (m["steps_to_success"] is None) == (m["successes"] == 0)
        for part in ("boundary", "within"):
            assert set(m["boundary_jump"][part]) == {"mean", "max", "n"}
        # Naive-style chunks of 4 in 25 steps: there are boundaries and interiors, and jumps are finite metres.
        assert m["boundary_jump"]["boundary"]["n"] > 0 and m["boundary_jump"]["within"]["n"] > 0
        assert 0 <= m["boundary_jump"]["boundary"]["mean"] <= m["boundary_jump"]["boundary"]["max"] < 1.0
        jerk = m["jerk"]
        assert jerk["mean_squared"] >= 0 and jerk["rms"] == pytest.approx(math.sqrt(jerk["mean_squared"]))
        assert 0 < m["latency_s"]["mean"] <= m["latency_s"]["max"] and m["latency_s"]["p95"] <= m["latency_s"]["max"]
        assert m["seeds"] == metrics["presets"]["clean"]["seeds"]  # paired layouts across presets
        assert (out / "rollouts" / f"{preset}.npz").is_file()
    for mode in ("naive", "align"):
        assert set(metrics["trajectory"][mode]) == {"boundary_jump", "jerk"}
    episodes = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(episodes) == 4 and {e["preset"] for e in episodes} == {"clean", "all"}


def test_evaluate_policy_writes_a_decodable_video_and_the_plot(evaluated):
    out = evaluated.parent
    metrics = json.loads(evaluated.read_text())
    episodes = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    for preset in ("clean", "all"):
        video = out / metrics["presets"][preset]["video"]
        with av.open(str(video)) as container:
            frames = sum(1 for _ in container.decode(video=0))
        first = next(e for e in episodes if e["preset"] == preset and e["episode"] == 0)
        assert frames == first["steps"] + 1  # one frame per action and the final state (videos=1)
    png = out / TRAJECTORY_PNG
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_evaluate_prints_the_metrics_path_last_and_matches_parallel_rollouts(exported, evaluated, tmp_path, capsys):
    cfg = Config(workdir=str(tmp_path))
    # The lead adds these two fields to Config; set as attributes until then.
    cfg.checkpoint = str(exported)
    cfg.eval = EvalConfig(**{**SMALL, "presets": ["clean"]}, workers=1)
    out = run_evaluate(cfg)
    printed = capsys.readouterr().out.strip().splitlines()
    assert printed[-1] == str(tmp_path / "evaluate" / METRICS) and out.path == tmp_path / "evaluate"
    assert (out.path / ".stage_complete.json").is_file()
    # Episodes are seeded by index: one in-process worker reproduces the two spawned ones exactly.
    here, there = np.load(out.path / "rollouts" / "clean.npz"), np.load(evaluated.parent / "rollouts" / "clean.npz")
    for key in here.files:
        if "latency" not in key:
            np.testing.assert_array_equal(here[key], there[key], err_msg=key)
    # Same settings (the worker count aside): reused, and the path is still the last line.
    cfg.eval = dataclasses.replace(cfg.eval, workers=2)
    assert run_evaluate(cfg).reused
    assert capsys.readouterr().out.strip().splitlines()[-1] == str(out.path / METRICS)


def test_flow_steps_on_an_act_export_is_one_line_naming_the_setting(exported):
    from evaluation.workers import load_policy

    with pytest.raises(ConfigError, match=r"eval.flow_steps=5 sets a π export's Euler steps .* is a 'act' export"):
        load_policy(str(exported), EvalConfig(flow_steps=5), "align")


def test_any_gymnasium_env_id(exported, tmp_path):
    import gymnasium

    env_id = "objmask-test/Tabletop-v0"
    if env_id not in gymnasium.registry:
        gymnasium.register(env_id, entry_point="data.sim.env:TabletopEnv", kwargs={"render_masks": False})
    cfg = EvalConfig(episodes=1, env_id=env_id, max_steps=12, videos=1, trajectory_steps=0, workers=1)
    metrics = json.loads(evaluate_policy(exported, cfg, EnvConfig(), tmp_path / "gym").read_text())
    assert list(metrics["presets"]) == [env_id] and metrics["presets"][env_id]["episode_steps"] == 12
    assert (tmp_path / "gym" / metrics["presets"][env_id]["video"]).is_file() and "trajectory" not in metrics


class _SizedEnv(gymnasium.Env):
    """A constructor that takes an image size but no cameras (what evaluate may hand it is what it accepts)."""

    observation_space = action_space = gymnasium.spaces.Box(0.0, 1.0, (1,))

    def __init__(self, height: int = 1, width: int = 1, shift: str = "clean"):
        self.height, self.width, self.shift = height, width, shift


def test_an_env_id_gets_the_policy_s_view_where_its_constructor_takes_it():
    from evaluation.envs import make_eval_env, policy_view_kwargs

    env_id = "objmask-test/Sized-v0"
    if env_id not in gymnasium.registry:
        gymnasium.register(env_id, entry_point=_SizedEnv, disable_env_checker=True)
    policy_config = {"cameras": ["top"], "image_size": [48, 64]}
    assert policy_view_kwargs(env_id, policy_config) == {"height": 48, "width": 64}  # no `cameras`: not taken
    cfg = EvalConfig(env_id=env_id, env_kwargs={"shift": "all"})
    env = make_eval_env(cfg, EnvConfig(), env_id, policy_config).unwrapped
    assert (env.height, env.width, env.shift) == (48, 64, "all")


def test_env_kwargs_need_an_env_id():
    with pytest.raises(ConfigError, match=r"eval.env_kwargs=\{'shift': 'all'\} needs eval.env_id"):
        validate_eval(EvalConfig(env_kwargs={"shift": "all"}))


def test_localisation_is_refused_in_another_world_before_any_rollout():
    with pytest.raises(ConfigError, match=r"eval.localisation=true .* eval.env_id='data.aloha.env:objmask/Aloha"):
        validate_eval(EvalConfig(env_id="data.aloha.env:objmask/AlohaTransferCube-v0", localisation=True))


def test_parallel_rollouts_with_a_bad_policy_option_fail_instead_of_hanging(exported, tmp_path):
    # A multiprocessing Pool respawns a worker whose initializer raises, forever: the stage must raise first.
    cfg = EvalConfig(**{**SMALL, "presets": ["clean"]}, workers=2, policy_opts={"steps_per_subtask": [3, 3]})
    with pytest.raises(ValueError, match="steps_per_subtask=\\[3, 3\\] is only used with switching='fixed'"):
        evaluate_policy(exported, cfg, EnvConfig(), tmp_path / "bad")


class ExpertAsPolicy:
    """The scripted expert behind InferencePolicy's interface, with a 'chunk' starting every 4 steps."""

    def __init__(self, env):
        self.env = env

    def reset(self, plan):
        from data.sim import ScriptedExpert

        self.plan, self.done, self.subtask_index, self.t = plan, False, 0, 0
        self.expert = ScriptedExpert(self.env, rng=np.random.default_rng(0), noise=0.0)
        self.expert.reset()

    def __call__(self, obs):
        action, index, done = self.expert.act()
        replanned = self.t % 4 == 0
        switched = "expert" if index != self.subtask_index and not self.done else None
        self.last_info = {
            "replanned": replanned, "subtask_index": index, "policy_latency_s": 1e-3 * replanned, "switched": switched
        }  # fmt: skip
        self.t += 1
        self.done = self.done or done
        self.subtask_index = len(self.plan) if self.done else index
        return action


def test_a_successful_rollout_stops_when_the_env_succeeds_and_the_plan_is_done():
    from data.sim import TabletopEnv
    from evaluation.metrics import preset_metrics
    from evaluation.rollout import rollout

    env = TabletopEnv(render_masks=False, cameras=("top",))
    seed = episode_env_seed(0, 10_000)
    result = rollout(env, ExpertAsPolicy(env), seed, budget=env.max_steps, preset="clean")
    assert result.success and result.plan_done and result.subtask_success == [True, True]
    # It ran on past the first success until the plan was done too, and stopped right there.
    assert result.steps_to_success <= result.steps < env.max_steps and result.success_steps[-1]
    m = preset_metrics([result])
    assert m["success_rate"] == 1.0 and m["steps_to_success"] == result.steps_to_success
    assert m["seconds_to_success"] == pytest.approx(result.steps_to_success / env.fps)
    assert [s["success_rate"] for s in m["subtask_success"]] == [1.0, 1.0]
    assert m["forward_latency_s"]["n"] == math.ceil(result.steps / 4) and m["latency_s"]["n"] == result.steps
    assert len(result.ee) == result.steps + 1 and m["jerk"]["n"] == result.steps - 2


def test_jumps_and_jerk_are_measured_only_where_the_env_declares_its_end_effector(monkeypatch):
    """The tabletop declares its state's and actions' dims 0-2 as the gripper's position and target (m); an env that
    declares none (joint-space arms such as gym-aloha's) gets no jumps, jerk or trajectory rather than joint angles
    read as metres, and nothing else of its rollout changes."""
    from data.sim import TabletopEnv
    from evaluation.metrics import episode_summary, preset_metrics
    from evaluation.rollout import rollout

    env = TabletopEnv(render_masks=False, cameras=("top",))
    seed = episode_env_seed(0, 10_000)
    declared = rollout(env, ExpertAsPolicy(env), seed, budget=12, preset="clean")
    monkeypatch.delitem(TabletopEnv.metadata, "end_effector_xyz")
    undeclared = rollout(env, ExpertAsPolicy(env), seed, budget=12, preset="clean")
    assert declared.ee.shape == (13, 3) and declared.ee_dims == (0, 1, 2)
    assert undeclared.ee is None and undeclared.ee_dims is None
    np.testing.assert_array_equal(undeclared.actions, declared.actions)
    measured, unmeasured = preset_metrics([declared]), preset_metrics([undeclared])
    # Replanned every 4 steps: boundaries at t = 4 and 8, the other 9 steps within a chunk; 13 positions, 10 jerks.
    assert measured["boundary_jump"]["boundary"]["n"] == 2 and measured["boundary_jump"]["within"]["n"] == 9
    assert measured["jerk"]["n"] == 10 and measured["jerk"]["rms"] > 0
    assert unmeasured["jerk"] == {"mean_squared": None, "rms": None, "n": 0}
    assert unmeasured["boundary_jump"]["boundary"]["n"] == unmeasured["boundary_jump"]["within"]["n"] == 0
    assert episode_summary(undeclared)["jerk"]["rms"] is None
    assert unmeasured["episode_steps"] == measured["episode_steps"] == 12


class SwitchesAtStep(ExpertAsPolicy):
    """The expert, but it also says it switched sub-task at step `at` (a checker that fired early)."""

    def __init__(self, env, at: int):
        super().__init__(env)
        self.at = at

    def __call__(self, obs):
        action = super().__call__(obs)
        if self.t - 1 == self.at:
            self.last_info["switched"] = "mask"
        return action


def test_a_switch_before_the_env_saw_the_sub_task_succeed_is_counted_false():
    from data.sim import TabletopEnv
    from evaluation.metrics import preset_metrics
    from evaluation.rollout import rollout

    env = TabletopEnv(render_masks=False, cameras=("top",))
    seed = episode_env_seed(0, 10_000)
    expert = rollout(env, ExpertAsPolicy(env), seed, budget=env.max_steps, preset="clean")
    # The expert moves on to the place only once its grasp holds: a switch, not a false one.
    assert expert.switches == {"expert": 1} and expert.false_switches == 0
    early = rollout(env, SwitchesAtStep(env, at=2), seed, budget=env.max_steps, preset="clean")
    assert early.switches == {"expert": 1, "mask": 1} and early.false_switches == 1
    assert preset_metrics([expert, early])["false_switches"] == 1


class MissesFirst(ExpertAsPolicy):
    """The expert with a recorded miss (collect.retry): it closes beside the object, reopens, and grasps it."""

    def reset(self, plan):
        super().reset(plan)
        from data.sim import ScriptedExpert

        self.expert = ScriptedExpert(self.env, rng=np.random.default_rng(0), noise=0.0, miss_offset=(0.045, 0.0))
        self.expert.reset()


def test_closes_are_counted_and_a_second_try_at_a_grasp_is_a_regrasp(monkeypatch):
    from data.sim import TabletopEnv
    from evaluation.metrics import episode_summary, preset_metrics
    from evaluation.rollout import rollout

    env = TabletopEnv(render_masks=False, cameras=("top",))
    seed = episode_env_seed(0, 10_000)
    once = rollout(env, ExpertAsPolicy(env), seed, budget=env.max_steps, preset="clean")
    twice = rollout(env, MissesFirst(env), seed, budget=env.max_steps, preset="clean")
    assert once.success and twice.success
    assert (once.closes, once.regrasped) == (1, False) and (twice.closes, twice.regrasped) == (2, True)
    assert episode_summary(twice)["closes"] == 2
    assert preset_metrics([once, twice])["regrasps"] == {"episodes": 1, "successes": 1}
    # An env that declares no gripper command (gym-aloha's two arms) has no closes counted.
    monkeypatch.delitem(TabletopEnv.metadata, "gripper_command")
    unknown = rollout(env, ExpertAsPolicy(env), seed, budget=12, preset="clean")
    assert unknown.closes is None and not unknown.regrasped


def _stderr_lines(proc) -> list[str]:
    return [line for line in proc.stderr.splitlines() if line.strip()]


@pytest.mark.slow
def test_stage_evaluate_in_a_process_ends_with_the_metrics_path(exported, tmp_path, train_cli):
    """As a user runs it (two rollout processes): the last line printed, on either stream, is metrics.json's path."""
    proc = train_cli(
        "stage=evaluate",
        f"checkpoint={exported}",
        f"workdir={tmp_path / 'w'}",
        "eval.episodes=1",
        "eval.presets=[clean]",
        "eval.max_steps=5",
        "eval.workers=2",
        "eval.videos=0",
        "eval.trajectory_steps=0",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    out = [line for line in proc.stdout.splitlines() if line.strip()]
    assert Path(out[-1]) == tmp_path / "w" / "evaluate" / METRICS and Path(out[-1]).is_file()
    noise = [line for line in _stderr_lines(proc) if "leaked" in line or "Warning" in line]
    assert not noise, proc.stderr


def test_a_truncated_weights_file_is_one_line_naming_it(exported, tmp_path, train_cli):
    broken = tmp_path / "broken"
    shutil.copytree(exported, broken)
    weights = broken / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[: weights.stat().st_size // 2])
    proc = train_cli("stage=evaluate", f"checkpoint={broken}", f"workdir={tmp_path / 'w'}", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = _stderr_lines(proc)
    assert len(lines) == 1 and lines[0].startswith(f"error: {weights}: not a readable safetensors file"), proc.stderr


def test_the_export_records_its_action_space_and_align_on_delta_actions_is_one_line(exported, tmp_path, train_cli):
    import json

    assert json.loads((exported / "config.json").read_text())["data"] == {"action_space": "absolute"}  # our tabletop
    delta = tmp_path / "delta"
    shutil.copytree(exported, delta)
    meta = json.loads((delta / "config.json").read_text())
    (delta / "config.json").write_text(json.dumps({**meta, "data": {"action_space": "delta"}}))
    proc = train_cli(
        "stage=evaluate", f"checkpoint={delta}", "eval.execution=align", f"workdir={tmp_path / 'w'}", cwd=tmp_path
    )
    assert proc.returncode == 2, proc.stderr
    lines = _stderr_lines(proc)
    assert len(lines) == 1 and lines[0].startswith("error: eval.execution: align compares"), proc.stderr
    assert "actions are deltas" in lines[0] and "allowed: naive, ensemble" in lines[0]
    assert not (tmp_path / "w" / "evaluate").exists()  # before any rollout


def test_oracle_offsets_move_every_object_the_same_distance_sideways_and_repeat_per_seed():
    from evaluation.envs import oracle_offsets, with_object_positions

    offsets = oracle_offsets(seed=7, n_objects=5, metres=0.02)
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), 0.02)
    assert (offsets[:, 2] == 0).all() and len({tuple(o) for o in offsets.round(6)}) == 5
    np.testing.assert_array_equal(offsets, oracle_offsets(seed=7, n_objects=5, metres=0.02))
    assert not np.allclose(offsets, oracle_offsets(seed=8, n_objects=5, metres=0.02))
    assert oracle_offsets(seed=7, n_objects=5, metres=0.0) is None
    info = {"object_positions": np.ones((5, 3))}
    moved = with_object_positions({}, info, offsets)["ground_truth.object_positions"]
    np.testing.assert_allclose(moved - 1.0, offsets, atol=1e-6)


def test_an_oracle_offset_on_a_policy_that_reads_pixels_is_refused():
    from data.sim import TabletopEnv
    from evaluation.rollout import rollout

    env = TabletopEnv(render_masks=False, cameras=("top",))
    with pytest.raises(ValueError, match="eval.oracle_offset_m=0.01 moves the oracle rung's positions"):
        rollout(env, ExpertAsPolicy(env), episode_env_seed(0, 10_000), budget=5, oracle_offset_m=0.01)


class NoisyExpert(ExpertAsPolicy):
    """The expert with noise from torch's global generator on its actions, as π's flow noise is drawn."""

    def __call__(self, obs):
        action = super().__call__(obs)
        return action + 0.01 * torch.randn(np.shape(action)).numpy().astype(np.asarray(action).dtype)


def test_a_sampling_policy_s_episode_plays_the_same_whatever_ran_before_and_leaves_the_generator_as_it_was():
    from data.sim import TabletopEnv
    from evaluation.rollout import rollout

    env = TabletopEnv(render_masks=False, cameras=("top",))
    seed = episode_env_seed(0, 10_000)
    torch.manual_seed(1)
    first = rollout(env, NoisyExpert(env), seed, budget=8, preset="clean")
    after_first = torch.rand(3)
    torch.manual_seed(2)
    torch.rand(100)  # another worker's history
    second = rollout(env, NoisyExpert(env), seed, budget=8, preset="clean")
    np.testing.assert_array_equal(first.actions, second.actions)
    torch.manual_seed(1)
    rollout(env, NoisyExpert(env), seed, budget=8, preset="clean")
    torch.testing.assert_close(torch.rand(3), after_first)  # the caller's stream goes on as if nothing drew from it
    other = rollout(env, NoisyExpert(env), episode_env_seed(1, 10_000), budget=8, preset="clean")
    assert not np.array_equal(other.actions[:1], first.actions[:1])  # another episode, other draws (and layout)
