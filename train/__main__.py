"""`python -m train stage=<collect|segment|triplets|fit|export|evaluate|all> workdir=DIR ...`"""

from __future__ import annotations

import sys

import hydra
from omegaconf import DictConfig, OmegaConf

from train.config import Config, register_configs

register_configs()


@hydra.main(config_path="../configs", config_name="config", version_base="1.3")
def main(dict_cfg: DictConfig) -> None:
    OmegaConf.resolve(dict_cfg)
    cfg: Config = OmegaConf.to_object(dict_cfg)

    from data.sim.gl import GLUnavailableError
    from train.atomic import StageOutputError
    from train.checkpoint import CheckpointError
    from train.config import ConfigError
    from train.stages import StageNotBuiltError, run

    try:
        run(cfg)
    except (ConfigError, StageOutputError, StageNotBuiltError, GLUnavailableError, CheckpointError,
            FloatingPointError) as err:
        # Expected, user-fixable problems: one line, non-zero exit, no traceback.
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
