# @package _global_
# The shift table (issue 25): every augmentation, and the focus backbone's gripper slot (vision.robot_slot: a heat map
# of the gripper, whose keypoint places a moved camera). See _shift.yaml.
defaults:
  - _shift
policy:
  vision:
    robot_slot: true
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
