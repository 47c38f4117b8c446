# @package _global_
# The shift table (issue 25): the oracle rung on the same data and budget. It reads the sub-task's true object
# positions and no pixels, so its success on a preset bounds what perception costs there (the presets change how
# the scene looks, never its physics: the `distractors` decoys do not collide). See _shift.yaml.
defaults:
  - _shift
policy:
  vision:
    backbone: oracle
    position_teacher: 0.0  # the positions are given: nothing to teach
  localization:
    enabled: false  # nothing to localise
eval:
  localisation: false  # no focus backbone to measure
results:
  cell:
    views: oracle  # no pixels
    augment: none
