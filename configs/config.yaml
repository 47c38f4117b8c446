# Composed by `python -m train`. The schema (train/config.py: Config) comes first, so a misspelt key or
# a wrongly typed value fails with the key and the value.
defaults:
  - base_config
  - policy: act
  # The object-centric levers for the chosen policy (configs/object_centric/<policy>.yaml, where one exists):
  # `object_centric=none` trains without them.
  - optional object_centric: ${policy}
  - logger: wandb
  - _self_

stage: all
workdir: runs/demo
seed: 0

# The main job's sizes (stage=all on 2 CPU cores; README "Quick start" has its time and success). Ablation
# presets pin their own (configs/experiment/_ablation.yaml).
collect:
  # Layouts: the policy must find the named object on tables it never saw. 600 (was 400): with 400 the policy
  # plateaued at 36-39/50 clean successes whether it trained 3000 or 6000 steps (README, table 0); more layouts
  # cost collect ~2 minutes now that its per-episode cost no longer grows with the dataset (data/collect/writer.py).
  episodes: 600
fit:
  steps: 3000
  batch_size: 32
  # 1e-3 (was 3e-4): the focus trunk, trained from scratch, was the slow learner; at 1e-3 its position estimate
  # reached in 1000 steps what took 2250 at 3e-4, and 8/20 clean successes at step 1000 against 0/20 (README, table 0).
  lr: 1e-3
  warmup_steps: 200
  data:
    # Full views only: sampling the masked / crop views too (paper 002's triplets) left the focus ACT at 0/20
    # clean successes after 2000 steps where full views gave 4/20 (shift 4, 400 demos; README, table 0).
    views: full
    # No random shift: at this budget it slowed learning (same 20 layouts after 3000 steps: 4/20 with shift 4,
    # 9/20 without; README, table 0). The training set's own default is 4 (fit.data.shift_pad=4 for long runs).
    shift_pad: 0
eval:
  episodes: 50
  # clean (the training look) and `all` (table, lighting, camera and distractors changed at once: issue 25's
  # robustness target); the last line states both. Every preset: eval.presets=[clean,distractors,table,lighting,camera,all]
  presets: [clean, all]

hydra:
  run:
    dir: ${workdir}/logs/${now:%Y%m%d-%H%M%S}
  sweep:
    dir: ${workdir}/multirun/${now:%Y%m%d-%H%M%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
