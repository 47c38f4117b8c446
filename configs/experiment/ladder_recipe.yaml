# @package _global_
# Table 0: the stronger one-command recipe (issue 17 asks for >= 95 % clean within 60 minutes of training, with
# every shift preset reported): the main job's policy (stage=all's defaults) trained for twice its steps,
# evaluated on every preset. See _ladder.yaml.
defaults:
  - _ladder
fit:
  steps: 6000
eval:
  presets: [clean, distractors, table, lighting, camera, all]
results:
  cell:
    rung: pixels+loc
