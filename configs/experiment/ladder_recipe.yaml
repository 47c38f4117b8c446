# @package _global_
# Table 0: the stronger one-command recipe (issue 17 asks for >= 95 % clean within 60 minutes of training, with
# every shift preset reported): the main job's policy (stage=all's defaults) on 2000 demonstrations, 8000 steps, and
# an EMA of the weights (decay 0.999, the exported weights), evaluated on every preset. On 400 demonstrations 6000
# steps reached 38/50 clean, on 1000 44/50, on 2000 with 8000 steps and the EMA 48/50 after 37 min of training
# steps (README, table 0). More layouts were the lever (the policy memorised layouts below ~1000); the EMA smooths
# the last ~1000 steps of the cosine schedule. See _ladder.yaml.
defaults:
  - _ladder
collect:
  episodes: 2000
fit:
  steps: 8000
  ema_decay: 0.999
export:
  use_ema: true
eval:
  presets: [clean, distractors, table, lighting, camera, all]
results:
  cell:
    rung: pixels+loc
