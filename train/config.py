"""The project config: every stage's typed config (each defined beside its stage), composed and registered in
Hydra's ConfigStore.

`configs/config.yaml` lists `base_config` first in its defaults, so an override with a wrong key or a
wrong type fails in Hydra with the key and the value. Checks that need more than a type (allowed
names, ranges) live in `validate_*` functions that stages call before any work starts.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

from data.collect.demonstrations import CollectConfig
from data.errors import ConfigError
from data.segment.config import SegmentConfig
from data.sim.config import EnvConfig
from data.triplets.build import TripletsConfig
from evaluation.config import EvalConfig
from evaluation.results import ResultsConfig
from models.export import ExportConfig
from train.fit_config import FitConfig


class Stage(Enum):
    collect = "collect"
    segment = "segment"
    triplets = "triplets"
    fit = "fit"
    export = "export"
    evaluate = "evaluate"
    all = "all"


# Pipeline order; `stage=all` runs these in turn.
PIPELINE: tuple[str, ...] = ("collect", "segment", "triplets", "fit", "export", "evaluate")


@dataclass
class Config:
    stage: Stage = Stage.all
    workdir: str = "runs/demo"
    # Where the data stages (collect, segment, triplets) read and write; empty = workdir. Experiments
    # that train several policies on one dataset point every cell here, so the data is built once and
    # reused (a stage reuses a completed output made with the same settings).
    data_workdir: str | None = None
    # An external LeRobotDataset for `segment` instead of DIR/collect.
    source: str | None = None
    debug: bool = False
    seed: int = 0
    overwrite: bool = False
    env: EnvConfig = field(default_factory=EnvConfig)
    collect: CollectConfig = field(default_factory=CollectConfig)
    segment: SegmentConfig = field(default_factory=SegmentConfig)
    triplets: TripletsConfig = field(default_factory=TripletsConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    export: ExportConfig = field(default_factory=ExportConfig)
    # The exported policy's name: `stage=export` writes checkpoints/<name>/.
    name: str = "demo"
    # stage=evaluate: the export folder to roll out (default: DIR/export) and the evaluation settings.
    checkpoint: str | None = None
    # Where stage=evaluate writes; empty = DIR/evaluate. Ablations that roll one policy out under several
    # evaluation settings give each its own folder (a folder is reused only for identical settings).
    evaluate_dir: str | None = None
    eval: EvalConfig = field(default_factory=EvalConfig)
    # An ablation cell: after `evaluate`, its metrics are recorded in <results.dir>/<results.table>.json.
    results: ResultsConfig = field(default_factory=ResultsConfig)
    # The policy group (`policy=act`): its `name` picks the class in models.policy.POLICIES, the other
    # keys are that policy's config fields, checked by its config class when the policy is built.
    policy: dict[str, Any] = field(default_factory=lambda: {"name": "act"})


def data_root(cfg: Config) -> Path:
    """The folder that holds the data stages' outputs (collect, segment, triplets)."""
    return Path(cfg.data_workdir or cfg.workdir)


def evaluate_root(cfg: Config) -> Path:
    """The folder stage=evaluate writes: `evaluate_dir`, else DIR/evaluate."""
    return Path(cfg.evaluate_dir or Path(cfg.workdir) / "evaluate")


def package_dir(name: str) -> str:
    """`${package_dir:pkg}` in a config: the folder of an installed package (e.g. one that ships a model)."""
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ConfigError(f"package '{name}' named in the config is not installed")
    return str(Path(spec.origin).parent)


def tiny_vision_tower() -> str:
    """`${tiny_vision_tower:}` in a config: the CPU demo's random SigLIP vision tower, built once into the cache."""
    from models.pi.tiny import demo_vision_tower

    return demo_vision_tower()


def only_if(value: Any, expected: Any, then: Any, otherwise: Any = None) -> Any:
    """`${only_if:${eval.switching},fixed,{...},{}}`: `then` when value == expected, else `otherwise`. For
    settings that one value of a sweep needs and the others refuse (InferencePolicy rejects
    steps_per_subtask under switching=mask rather than ignore it)."""
    return then if value == expected else otherwise


def referral_label(share: float, related: bool, lookalikes: float, repeat: int) -> float | str:
    """`${referral_label:...}`: a results cell's `referral` label (configs/experiment/_shift.yaml). The share alone,
    a number as every cell before fit.data.referral_related / referral_lookalikes / lookalike_repeat recorded it, so
    a rerun of such a cell replaces its row; else the share with the draw's settings, e.g. `0.5 + related +
    look-alikes 1.0 x3` (no comma: the label is a cell of a YAML list in benchmarks/tables.yaml)."""
    if not related and not lookalikes and repeat == 1:
        return share
    related_text = " + related" if related else ""
    lookalike_text = f" + look-alikes {lookalikes}" if lookalikes else ""
    return f"{share}{related_text}{lookalike_text}" + (f" x{repeat}" if repeat != 1 else "")


def register_configs() -> None:
    schema = OmegaConf.structured(Config)
    # Maps keyed by the user's own names (a camera's mask key, an env's keyword): Hydra puts the whole config in
    # struct mode, which refuses `segment.mask_keys.top=KEY` ("Key 'top' is not in struct") unless the user knows to
    # write `+`; these nodes take new keys (the stage's own check still refuses a camera the dataset lacks).
    for node in (schema.segment.mask_keys, schema.eval.env_kwargs):
        OmegaConf.set_struct(node, False)
    ConfigStore.instance().store(name="base_config", node=schema)
    OmegaConf.register_new_resolver("package_dir", package_dir, replace=True)
    OmegaConf.register_new_resolver("only_if", only_if, replace=True)
    OmegaConf.register_new_resolver("referral_label", referral_label, replace=True)
    # Cached: a config reads it more than once (the policy dict is copied), and it builds files the first time.
    OmegaConf.register_new_resolver("tiny_vision_tower", tiny_vision_tower, replace=True, use_cache=True)


def compose_policy(overrides: list[str]) -> dict[str, Any]:
    """The `policy` group as `python -m train <overrides>` composes it (e.g. ["policy=pi"], ["+experiment=ladder_pi"]),
    resolved, without its `name`: for scripts (benchmarks) that build a policy outside the CLI."""
    from hydra import compose, initialize_config_dir

    register_configs()
    config_dir = Path(__file__).resolve().parents[1] / "configs"
    with initialize_config_dir(config_dir=str(config_dir), version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides)
    policy = OmegaConf.to_container(cfg.policy, resolve=True)
    policy.pop("name")
    return policy
