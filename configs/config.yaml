# Composed by `python -m train`. The schema (train/config.py: Config) comes first, so a misspelt key or
# a wrongly typed value fails with the key and the value.
defaults:
  - base_config
  - policy: act
  - logger: wandb
  - _self_

stage: all
workdir: runs/demo
seed: 0

hydra:
  run:
    dir: ${workdir}/logs/${now:%Y%m%d-%H%M%S}
  sweep:
    dir: ${workdir}/multirun/${now:%Y%m%d-%H%M%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
