"""`python scripts/evaluate.py checkpoint=checkpoints/demo eval.episodes=2 eval.presets=[clean,all]`

The same as `python -m train stage=evaluate ...`: rolls the exported policy out under each shift preset into
`${workdir}/evaluate/` (built atomically, reused when nothing changed; `overwrite=true` redoes it) and prints the
path of its metrics.json as the last line. Without `checkpoint=` it evaluates the pipeline's `${workdir}/export`.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

# Run as a file, the project root is not on sys.path.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from train.config import Config, register_configs  # noqa: E402

register_configs()


@hydra.main(config_path="../configs", config_name="config", version_base="1.3")
def main(dict_cfg: DictConfig) -> None:
    OmegaConf.resolve(dict_cfg)
    cfg: Config = OmegaConf.to_object(dict_cfg)

    from data.errors import PipelineError
    from train.stages import run_evaluate

    try:
        run_evaluate(cfg)
    except PipelineError as err:  # expected, user-fixable (data/errors.py): one line, no traceback
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
