"""`stage=collect`: roll the scripted expert out in the tabletop and write a LeRobotDataset v3.

Episodes are seeded by their attempt index (not by worker), so the dataset is the same for any number
of workers. Workers simulate and render; the main process writes with lerobot's own writer, in
attempt order, keeping the first `episodes` successful attempts (failed ones too with `keep_failed`).

Besides lerobot's own files the dataset holds (see README, "Dataset layout"):
    meta/tabletop/info.json       what the ground-truth features mean, the env settings
    meta/tabletop/episodes.jsonl  per episode: seed, success, instruction, sub-tasks (frame ranges,
                                  object ids), object metadata (name, colour, shape, size, role)
    contact_sheet.png             a few frames per camera with the ground-truth masks overlaid
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from data import keys
from data.collect.writer import create_dataset, finalize, quiet_encoders, remove_staging_images, save_episode
from data.errors import ConfigError
from data.sim.config import EnvConfig
from data.sim.limits import MAX_OBJECTS, SHIFT_PRESETS, TASK_FAMILIES, TRAINING_LOOKS

SIDECAR = Path("meta") / "tabletop"


WORLDS = ("tabletop", "aloha")
# The most a recorded miss turns away from the pads' width axis: past the pad's half-width plus an object's half-size
# (1.2 + 2.25 cm) along x at the smallest miss, so the pads close beside the object rather than on it.
MISS_TURN_DEG = 25.0
MISS_STREAM = 7  # the recorded miss's random stream of an attempt, apart from the layout's and the expert's
LOOKALIKE_STREAM = 8  # whether an attempt's layout gets a look-alike (collect.lookalikes), a stream of its own too


@dataclass
class CollectConfig:
    # tabletop: the built-in clutter tabletop (data/sim); aloha: gym-aloha's bimanual transfer-cube world
    # (data/aloha; `pip install -e .[aloha]`), whose only task is `transfer_cube`.
    world: str = "tabletop"
    task: str = "pick_place"
    episodes: int = 20
    # Scale of the expert's waypoint and action noise (0 = noiseless).
    noise: float = 1.0
    # Visual preset the demonstrations are rendered under (training data is normally `clean`).
    shift: str = "clean"
    # Simulation processes beside the main one, which writes the dataset (lerobot's writer: video
    # encoding, stats) and is the bottleneck on 2 cores; 0 simulates in the main process.
    workers: int = 1
    # Failed expert episodes are dropped by default; the success rate is still reported.
    keep_failed: bool = False
    # Recorded misses (issue 25): the share of episodes whose expert closes its first grasp beside the object on
    # purpose, then reopens, rises and grasps it (data/sim/expert.py); their miss frames are marked (keys.EXPERT_MISS)
    # and never start a training chunk. 0 = none (the dataset then has no such column).
    retry: float = 0.0
    # [min, max] cm of the miss from the object's centre, drawn uniformly, along the pads' width (x) turned by up to
    # MISS_TURN_DEG: a miss along the jaws' closing axis (y) would land a pad on the object instead of beside it.
    miss_cm: list[float] = field(default_factory=lambda: [4.0, 5.5])
    # Look-alike layouts (issue 25): the share of episodes in which one distractor takes the colour of the named
    # object of its kind (the target's for a movable one, the receptacle's for a receptacle), with another shape, so
    # that only the shape word tells them apart (data/sim/tasks.py: add_lookalike). Why: every failure of the strong
    # recipe was on such a layout, which the draw makes about a third of the time for an object and a fifteenth
    # for a receptacle. The evaluation's layouts stay the draw's own. 0 = none.
    lookalikes: float = 0.0
    # Attempts allowed per requested episode before collect gives up.
    max_attempts_per_episode: float = 2.0
    contact_sheet: bool = True
    repo_id: str = "local/tabletop"


def validate_collect(cfg: CollectConfig) -> None:
    if cfg.world not in WORLDS:
        raise ConfigError(f"collect.world='{cfg.world}' is not a world; allowed: {', '.join(WORLDS)}")
    # The aloha world's task and looks are its own (data/aloha/limits.py, checked by train/stages.py: check_collect).
    tabletop = cfg.world == "tabletop"
    if tabletop and cfg.task not in TASK_FAMILIES:
        raise ConfigError(f"collect.task='{cfg.task}' is not a task family; allowed: {', '.join(TASK_FAMILIES)}")
    if cfg.episodes < 1:
        raise ConfigError(f"collect.episodes={cfg.episodes} must be at least 1")
    if tabletop and cfg.shift not in SHIFT_PRESETS + TRAINING_LOOKS:
        raise ConfigError(
            f"collect.shift='{cfg.shift}' is not a shift preset; allowed: {', '.join(SHIFT_PRESETS + TRAINING_LOOKS)}"
        )
    if cfg.workers < 0:
        raise ConfigError(f"collect.workers={cfg.workers} must be >= 0")
    if cfg.noise < 0:
        raise ConfigError(f"collect.noise={cfg.noise} must be >= 0")
    if isinstance(cfg.retry, bool) or not isinstance(cfg.retry, int | float) or not 0 <= cfg.retry <= 1:
        raise ConfigError(f"collect.retry={cfg.retry!r} is out of range; allowed: a number in [0, 1] (0 = no misses)")
    lo_hi = list(cfg.miss_cm)
    if len(lo_hi) != 2 or not all(isinstance(v, int | float) and 0 < v <= 15 for v in lo_hi) or lo_hi[0] > lo_hi[1]:
        raise ConfigError(f"collect.miss_cm={lo_hi} is invalid; allowed: [min, max] cm with 0 < min <= max <= 15")
    if cfg.retry and not tabletop:
        raise ConfigError(f"collect.retry={cfg.retry} records the tabletop expert's misses; collect.world="
                          f"'{cfg.world}' has no such expert; allowed there: 0")
    la = cfg.lookalikes
    if isinstance(la, bool) or not isinstance(la, int | float) or not 0 <= la <= 1:
        raise ConfigError(f"collect.lookalikes={la!r} is out of range; allowed: a number in [0, 1] (0 = none)")
    if la and not tabletop:
        raise ConfigError(f"collect.lookalikes={la} recolours the tabletop's distractors; collect.world="
                          f"'{cfg.world}' draws its own scene; allowed there: 0")
    if cfg.max_attempts_per_episode < 1:
        raise ConfigError(f"collect.max_attempts_per_episode={cfg.max_attempts_per_episode} must be >= 1")


@dataclass
class EpisodeRecord:
    """One expert rollout. `frames[key]` stacks a per-frame feature along axis 0 (T, ...)."""

    attempt: int
    seed: int
    success: bool
    instruction: str
    frames: dict[str, np.ndarray]
    subtasks: list[dict[str, Any]]
    objects: list[dict[str, Any]]
    subtask_success: list[bool]
    sim_seconds: float
    miss_offset: tuple[float, float] | None = None  # the recorded miss, m from the object (CollectConfig.retry)
    lookalike: int | None = None  # the instance id of the distractor recoloured as a look-alike (.lookalikes)

    @property
    def length(self) -> int:
        return len(self.frames[keys.ACTION])


@dataclass
class CollectSummary:
    episodes: int
    frames: int
    attempts: int
    expert_successes: int
    seconds: float
    root: str
    per_episode_length: list[int] = field(default_factory=list)

    @property
    def expert_success_rate(self) -> float:
        return self.expert_successes / max(self.attempts, 1)

    @property
    def frames_per_second(self) -> float:
        return self.frames / max(self.seconds, 1e-9)

    def as_dict(self) -> dict[str, Any]:
        return {
            **asdict(self),
            "expert_success_rate": self.expert_success_rate,
            "frames_per_second": self.frames_per_second,
        }


def episode_seed(seed: int, attempt: int) -> np.random.SeedSequence:
    """The seed sequence of one attempt: independent of worker count and of every other attempt."""
    return np.random.SeedSequence([seed, attempt])


def make_env(env_cfg: EnvConfig, task: str, shift: str):
    from data.sim import TabletopEnv

    return TabletopEnv(
        task=task,
        n_distractors=env_cfg.n_distractors,
        shift=shift,
        height=env_cfg.height,
        width=env_cfg.width,
        cameras=tuple(env_cfg.cameras),
        render_masks=True,
        control_hz=env_cfg.control_hz,
    )


def miss_offset(seed: int, attempt: int, retry: float, miss_cm: list[float]) -> tuple[float, float] | None:
    """The attempt's recorded miss, (x, y) m from the object, or None: drawn with probability `retry` from a stream of
    its own, so the layouts and the expert's noise are those of the same attempt without misses."""
    if retry <= 0:
        return None
    rng = np.random.default_rng(np.random.SeedSequence([seed, attempt, MISS_STREAM]))
    if rng.random() >= retry:
        return None
    distance = rng.uniform(*miss_cm) / 100.0
    angle = np.deg2rad(rng.uniform(-MISS_TURN_DEG, MISS_TURN_DEG)) + np.pi * rng.integers(2)
    return float(distance * np.cos(angle)), float(distance * np.sin(angle))


def wants_lookalike(seed: int, attempt: int, lookalikes: float) -> bool:
    """Whether the attempt's layout gets a look-alike (CollectConfig.lookalikes), on a stream of its own."""
    if lookalikes <= 0:
        return False
    return bool(np.random.default_rng(np.random.SeedSequence([seed, attempt, LOOKALIKE_STREAM])).random() < lookalikes)


def rollout_expert(env, attempt: int, seed: int, noise: float, retry: float = 0.0,
                   miss_cm: list[float] | None = None, lookalikes: float = 0.0) -> EpisodeRecord:
    """Run the scripted expert for one episode and record every frame (observation before its action); with
    `retry` > 0 some attempts record a miss first (CollectConfig.retry), marked per frame in keys.EXPERT_MISS; with
    `lookalikes` > 0 some layouts get a look-alike distractor (CollectConfig.lookalikes)."""
    from data.sim import ScriptedExpert

    seq = episode_seed(seed, attempt)
    env_seed = int(seq.generate_state(1)[0])
    started = time.perf_counter()
    lookalike = wants_lookalike(seed, attempt, lookalikes)
    obs, info = env.reset(seed=env_seed, options={"lookalike": True} if lookalike else None)
    offset = miss_offset(seed, attempt, retry, miss_cm or CollectConfig().miss_cm)
    expert = ScriptedExpert(env, rng=np.random.default_rng(seq.spawn(1)[0]), noise=noise, miss_offset=offset)
    expert.reset()
    spec = env.task_spec
    cameras = list(info["masks"])
    n_objects = len(env.objects)
    if n_objects > MAX_OBJECTS:
        raise RuntimeError(f"scene has {n_objects} objects, more than MAX_OBJECTS={MAX_OBJECTS}")

    rows: dict[str, list[np.ndarray]] = {}

    def record(name: str, value: np.ndarray) -> None:
        rows.setdefault(name, []).append(value)

    subtask_index = 0
    while True:
        action, subtask_index, done = expert.act()
        if done:
            break
        for cam in cameras:
            record(keys.image_key(cam), obs[keys.image_key(cam)])
            record(keys.mask_key(cam), info["masks"][cam])
        record(keys.OBS_STATE, np.asarray(obs[keys.OBS_STATE], dtype=np.float32))
        record(keys.ACTION, np.asarray(action, dtype=np.float32))
        record(keys.SUBTASK_INDEX, np.array([subtask_index], dtype=np.int64))
        record(keys.SUBTASK_OBJECTS, np.asarray(spec.subtasks[subtask_index].objects, dtype=np.int64))
        positions = np.zeros((MAX_OBJECTS, 3), dtype=np.float32)
        positions[:n_objects] = info["object_positions"]
        record(keys.GT_OBJECT_POSITIONS, positions)
        if retry > 0:
            record(keys.EXPERT_MISS, np.array([int(expert.in_miss)], dtype=np.int64))
        obs, _, _, truncated, info = env.step(action)
        if truncated:
            break

    frames = {name: np.stack(values) for name, values in rows.items()}
    labels = frames[keys.SUBTASK_INDEX][:, 0] if frames else np.zeros(0, dtype=np.int64)
    subtasks = []
    for index, sub in enumerate(spec.subtasks):
        where = np.flatnonzero(labels == index)
        subtasks.append(
            {
                "index": index,
                "kind": sub.kind,
                "instruction": sub.instruction,
                "objects": [int(o) for o in sub.objects],
                # Inclusive frame range the expert spent on it; None if it never got there.
                "start": int(where[0]) if len(where) else None,
                "end": int(where[-1]) if len(where) else None,
            }
        )
    return EpisodeRecord(
        attempt=attempt,
        seed=env_seed,
        success=bool(info["success"]),
        instruction=spec.instruction,
        frames=frames,
        subtasks=subtasks,
        objects=[asdict(o) for o in env.objects],
        subtask_success=[bool(s) for s in info["subtask_success"]],
        sim_seconds=time.perf_counter() - started,
        miss_offset=offset,
        lookalike=env.lookalike.instance_id if env.lookalike is not None else None,
    )


# --- worker processes: one env (and so one MuJoCo renderer) per process --------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(env_cfg: EnvConfig, cfg: CollectConfig, seed: int) -> None:
    from data.sim.gl import ensure_gl

    ensure_gl()
    _WORKER.update(env=make_env(env_cfg, cfg.task, cfg.shift), seed=seed, noise=cfg.noise, retry=cfg.retry,
                   miss_cm=list(cfg.miss_cm), lookalikes=cfg.lookalikes)


def _worker_rollout(attempt: int) -> EpisodeRecord:
    w = _WORKER
    return rollout_expert(w["env"], attempt, w["seed"], w["noise"], w["retry"], w["miss_cm"], w["lookalikes"])


def _rollouts(cfg: CollectConfig, env_cfg: EnvConfig, seed: int, max_attempts: int) -> Iterator[EpisodeRecord]:
    """Episodes in attempt order; the caller stops iterating once it has enough."""
    if cfg.workers == 0:
        _init_worker(env_cfg, cfg, seed)
        try:
            for attempt in range(max_attempts):
                yield _worker_rollout(attempt)
        finally:
            _WORKER.pop("env").close()
        return
    # spawn: a fresh interpreter per worker, so no GL context or renderer is inherited through fork.
    ctx = mp.get_context("spawn")
    with ctx.Pool(cfg.workers, _init_worker, (env_cfg, cfg, seed)) as pool:
        yield from pool.imap(_worker_rollout, range(max_attempts))
        # Leaving the `with` terminates the workers still simulating attempts we no longer need.


def dataset_features(env_cfg: EnvConfig, retry: float = 0.0) -> dict[str, dict[str, Any]]:
    h, w = env_cfg.height, env_cfg.width
    features: dict[str, dict[str, Any]] = {}
    for cam in env_cfg.cameras:
        features[keys.image_key(cam)] = {
            "dtype": "video",
            "shape": (h, w, 3),
            "names": ["height", "width", "channels"],
        }
    for cam in env_cfg.cameras:
        features[keys.mask_key(cam)] = {"dtype": "uint8", "shape": (h, w), "names": ["height", "width"]}
    xyzg = ["x", "y", "z", "gripper"]
    features[keys.OBS_STATE] = {"dtype": "float32", "shape": (4,), "names": xyzg}
    features[keys.ACTION] = {"dtype": "float32", "shape": (4,), "names": xyzg}
    features[keys.SUBTASK_INDEX] = {"dtype": "int64", "shape": (1,), "names": None}
    features[keys.SUBTASK_OBJECTS] = {"dtype": "int64", "shape": (2,), "names": ["target", "related"]}
    features[keys.GT_OBJECT_POSITIONS] = {
        "dtype": "float32",
        "shape": (MAX_OBJECTS, 3),
        "names": ["object", "xyz"],
    }
    if retry > 0:
        features[keys.EXPERT_MISS] = {"dtype": "int64", "shape": (1,), "names": None}
    return features


def _sidecar_info(cfg: CollectConfig, env_cfg: EnvConfig, seed: int) -> dict[str, Any]:
    return {
        "format": "tabletop-ground-truth/1",
        "task_family": cfg.task,
        "shift": cfg.shift,
        "seed": seed,
        "noise": cfg.noise,
        **({"retry": cfg.retry, "miss_cm": list(cfg.miss_cm)} if cfg.retry > 0 else {}),
        **({"lookalikes": cfg.lookalikes} if cfg.lookalikes > 0 else {}),
        "env": asdict(env_cfg),
        "max_objects": MAX_OBJECTS,
        "state": "end-effector position x, y, z (m, world frame) + gripper closure (0 open .. 1 closed)",
        "action": "absolute end-effector target x, y, z (m, world frame) + gripper command (0 open .. 1 closed)",
        "features": {
            keys.mask_key("<camera>"): "(H, W) uint8 object instance ids; 0 = no object; id i is objects[i-1]; "
            f"{keys.ROBOT_INSTANCE} = the gripper",
            keys.GT_OBJECT_POSITIONS: "(max_objects, 3) float32 world positions; row i is instance id i+1; "
            "rows past the episode's object count are zero",
            keys.SUBTASK_INDEX: "(1,) int64 index into the episode's sub-tasks (episodes.jsonl)",
            keys.SUBTASK_OBJECTS: "(2,) int64 instance ids (target, related object of a place); 0 = none",
            **({keys.EXPERT_MISS: "(1,) int64 1 on the frames of the expert's recorded miss (collect.retry); no "
                "training chunk holds one"} if cfg.retry > 0 else {}),
        },
    }


def collect_demonstrations(out: Path, cfg: CollectConfig, env_cfg: EnvConfig, seed: int) -> CollectSummary:
    """Write `cfg.episodes` expert demonstrations to a new LeRobotDataset at `out` (must not exist)."""

    out = Path(out)
    quiet_encoders()
    started = time.perf_counter()
    dataset = create_dataset(
        repo_id=cfg.repo_id,
        fps=env_cfg.control_hz,
        features=dataset_features(env_cfg, cfg.retry),
        root=out,
        robot_type="tabletop_floating_gripper",
    )
    max_attempts = attempts_needed(cfg)
    summary = write_records(
        out, dataset, _rollouts(cfg, env_cfg, seed, max_attempts), cfg, env_cfg.control_hz, cfg.task,
        list(env_cfg.cameras), started, shortage_hint=" or lower collect.noise",
    )
    (out / SIDECAR / "info.json").write_text(json.dumps(_sidecar_info(cfg, env_cfg, seed), indent=2))
    return summary


def attempts_needed(cfg: CollectConfig) -> int:
    return max(cfg.episodes, int(np.ceil(cfg.episodes * cfg.max_attempts_per_episode)))


def write_records(out: Path, dataset, records: Iterator[EpisodeRecord], cfg: CollectConfig, fps: int, task: str,
                  cameras: list[str], started: float, shortage_hint: str = "") -> CollectSummary:
    """Write `records` in attempt order, the successful ones (every one with `keep_failed`), until `cfg.episodes`
    are kept: their frames through lerobot's writer, their rows of meta/tabletop/episodes.jsonl and their sub-task
    language; then finalize the dataset and draw the contact sheet of the first (the sidecar's info.json is the
    caller's: it says what the world's features mean)."""
    from data.collect.language import write_subtask_language

    # Only what the end of the stage needs, not the records: 400 episodes' frames (images and masks) held 6 GB and
    # slowed every later episode and stage in the process.
    lengths: list[int] = []
    language: dict[int, list[dict[str, Any]]] = {}
    first: EpisodeRecord | None = None
    missed: EpisodeRecord | None = None  # the first kept episode with a recorded miss (collect.retry)
    attempts = successes = 0
    (out / SIDECAR).mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=cfg.episodes, desc=f"collect {task}", unit="ep", dynamic_ncols=True)
    with open(out / SIDECAR / "episodes.jsonl", "w") as sidecar:
        for record in records:
            attempts += 1
            successes += record.success
            bar.set_postfix(expert_success=f"{successes}/{attempts}", refresh=False)
            if record.success or cfg.keep_failed:
                write_episode(dataset, record)
                sidecar.write(json.dumps(episode_metadata(len(lengths), record)) + "\n")
                language[len(lengths)] = language_rows(record, fps)
                lengths.append(record.length)
                first = first or record
                if missed is None and record.miss_offset is not None:
                    missed = record
                bar.update(1)
            if len(lengths) == cfg.episodes:
                break
    bar.close()
    finalize(dataset)
    remove_staging_images(out)
    if len(lengths) < cfg.episodes:
        raise RuntimeError(
            f"the expert solved only {successes} of {attempts} attempts of '{task}', fewer than "
            f"collect.episodes={cfg.episodes}; raise collect.max_attempts_per_episode{shortage_hint}"
        )
    write_subtask_language(out, language)
    if cfg.contact_sheet:
        from data.collect.contact_sheet import save_contact_sheet

        save_contact_sheet(first, out / "contact_sheet.png", cameras=list(cameras))
        if missed is not None:
            from data.collect.contact_sheet import miss_times

            save_contact_sheet(missed, out / "contact_sheet_miss.png", cameras=list(cameras), times=miss_times(missed))
    summary = CollectSummary(
        episodes=len(lengths),
        frames=sum(lengths),
        attempts=attempts,
        expert_successes=successes,
        seconds=time.perf_counter() - started,
        root=str(out),
        per_episode_length=lengths,
    )
    print(
        f"[collect] {summary.episodes} episodes, {summary.frames} frames, expert success "
        f"{summary.expert_successes}/{summary.attempts} ({100 * summary.expert_success_rate:.0f}%), "
        f"{summary.frames_per_second:.1f} frames/s"
    )
    return summary


def write_episode(dataset, record: EpisodeRecord) -> None:
    for t in range(record.length):
        frame = {name: values[t] for name, values in record.frames.items()}
        frame[keys.TASK] = record.instruction
        dataset.add_frame(frame)
    save_episode(dataset)


def episode_metadata(episode_index: int, record: EpisodeRecord) -> dict[str, Any]:
    return {
        "episode_index": episode_index,
        "attempt": record.attempt,
        "seed": record.seed,
        "success": record.success,
        "length": record.length,
        "instruction": record.instruction,
        "subtasks": record.subtasks,
        "subtask_success": record.subtask_success,
        "objects": record.objects,
        **({"miss_offset": list(record.miss_offset)} if record.miss_offset is not None else {}),
        **({"lookalike": record.lookalike} if record.lookalike is not None else {}),
    }


def language_rows(record: EpisodeRecord, fps: int) -> list[dict[str, Any]]:
    """lerobot `language_persistent` rows of style `subtask`: each active from its first frame on."""
    return [
        {"content": sub["instruction"], "timestamp": sub["start"] / fps}
        for sub in record.subtasks
        if sub["start"] is not None
    ]
