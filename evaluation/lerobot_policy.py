"""A policy trained by LeRobot's own `lerobot-train` (its `pretrained_model` folder), rolled out by stage=evaluate
beside ours on the same env, layouts and metrics: the baseline of issue 27's transfer-cube cells.

The policy runs as lerobot-eval runs it: the observation converted to LeRobot's batch (images channel-first floats
in [0, 1], the state, the task string), its own preprocessor (normaliser, batch and device steps), `select_action`
(its own chunk queue or temporal ensembling, as its config says), its own postprocessor (unnormaliser). Ours plans
sub-tasks; LeRobot's policies do not, so this one reports a single sub-task that is done as soon as the env says so.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from data.keys import OBS_IMAGES, OBS_STATE, TASK


def is_lerobot_folder(path: str | Path) -> bool:
    """A LeRobot `pretrained_model` folder: config.json with a policy `type` and the processor files beside it."""
    path = Path(path)
    config = path / "config.json"
    if not config.is_file() or not (path / "policy_preprocessor.json").is_file():
        return False
    return "type" in json.loads(config.read_text())


def lerobot_record(path: str | Path) -> dict[str, Any]:
    """What evaluate reads from an export's record (check_export_folder), for a LeRobot folder: the policy's name,
    and its cameras, image size and chunking in our config's terms."""
    config = json.loads((Path(path) / "config.json").read_text())
    visual = {k: v for k, v in config["input_features"].items() if v["type"] == "VISUAL"}
    shapes = {tuple(v["shape"][1:]) for v in visual.values()}
    if len(shapes) > 1:
        raise ValueError(f"{path}: the LeRobot policy's cameras differ in size ({sorted(shapes)}); evaluate renders "
                         "one size for every camera")
    return {
        "policy": f"lerobot:{config['type']}",
        "config": {
            "cameras": [k.removeprefix(f"{OBS_IMAGES}.") for k in visual],
            "image_size": list(next(iter(shapes))) if shapes else None,
            "chunk_size": config.get("chunk_size"),
            "n_action_steps": config.get("n_action_steps"),
        },
    }


class LeRobotPolicy:
    """The rollout's policy interface (evaluation/rollout.py) around a LeRobot PreTrainedPolicy."""

    privileged = False

    def __init__(self, path: str | Path, device: str = "cpu"):
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        path = str(Path(path).resolve())
        config = PreTrainedConfig.from_pretrained(path)
        config.device = device
        self.policy = get_policy_class(config.type).from_pretrained(path, config=config)
        self.policy.eval()
        self.preprocess, self.postprocess = make_pre_post_processors(config, pretrained_path=path)
        self.meta = lerobot_record(path)
        self.cameras = self.meta["config"]["cameras"]
        self.instruction = ""
        self.subtask_index = 0
        self.done = True  # no sub-task plan: the episode ends when the env reports success
        self.last_info: dict[str, Any] = {}

    def reset(self, plan: list[str] | None = None, **_: Any) -> None:
        self.policy.reset()
        self.preprocess.reset()
        self.postprocess.reset()
        # The rollout hands over the sub-task plan; a LeRobot policy was trained on the episode's one `task` string.
        # ACT reads no text at all; a language policy gets the plan's instructions in order.
        self.instruction = " then ".join(p for p in (plan or []) if p)

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        import time

        import torch

        started = time.perf_counter()
        batch: dict[str, Any] = {OBS_STATE: torch.as_tensor(np.asarray(obs[OBS_STATE], np.float32))[None]}
        for camera in self.cameras:
            image = torch.as_tensor(np.ascontiguousarray(obs[f"{OBS_IMAGES}.{camera}"]))
            batch[f"{OBS_IMAGES}.{camera}"] = image.permute(2, 0, 1)[None].float() / 255.0
        batch[TASK] = [self.instruction]
        with torch.inference_mode():
            action = self.postprocess(self.policy.select_action(self.preprocess(batch)))
        self.last_info = {"policy_latency_s": time.perf_counter() - started}
        return action.squeeze(0).cpu().numpy().astype(np.float32)
