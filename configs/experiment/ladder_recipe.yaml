# @package _global_
# Table 0: the stronger one-command recipe (issue 17 asks for >= 95 % clean within 60 minutes of training, with
# every shift preset reported): the main job's policy (stage=all's defaults) on 1000 demonstrations, trained for
# twice its steps, evaluated on every preset. 1000 (was the main job's 400): on 400 the 6000 steps reached 38/50
# clean, on 1000 44/50 (README, table 0). See _ladder.yaml.
defaults:
  - _ladder
collect:
  episodes: 1000
fit:
  steps: 6000
eval:
  presets: [clean, distractors, table, lighting, camera, all]
results:
  cell:
    rung: pixels+loc
