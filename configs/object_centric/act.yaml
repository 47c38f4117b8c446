# @package _global_
# The object-centric levers the main job trains the focus ACT with (issue 25; config.yaml selects this file by the
# policy's name, `object_centric: ${policy}`, so a policy without a file here trains as configured). They are the
# best 600-demonstration, 3000-step cell of the shift table (README table 1, `with gripper swap 0.5`: 41/41/38/36/
# 38/29 of 50 on clean / distractors / table / lighting / camera / all, against the earlier full-view main job's
# 42/33/17/11/27/7), measured with align execution; the main job executes with temporal ensembling. A fresh clone's
# `bash scripts/setup.sh` with them (2026-12-25, 2-core AMD EPYC Zen 5): 40/50 clean, 30/50 all, 40/38/37/38 on the
# single presets, 21.2 min end to end (README, Quick start).
# `object_centric=none` trains the earlier full-view main job; every preset measured before 2026-12-25 pins it.
fit:
  # On a dataset without the tabletop's own segmentation (every object's and the gripper's masks, the objects' names)
  # and true positions, the fit turns these levers off in one line instead of refusing them (train/levers.py).
  adapt_levers: true
  data:
    # Paper 002's object-level augmentation done per sample from the masks (the background, the table and the
    # distractors replaced or recoloured around the sub-task's objects and the robot), photometric and geometric
    # ones, each on half the training samples; half the table recolours in the robot's own colour, so that the
    # gripper is also seen on a table of its tone (data/triplets/sample_augment.py).
    augment:
      ops: [background, table, distractors, photometric, geometric]
      robot_table: 0.5
    # Half the samples also name another object of the scene, whose masks train the heat maps under that
    # instruction (one more backbone pass): without it no backbone read the shape word (README table 1).
    referral: 0.5
policy:
  vision:
    peak_window: [5, 0]  # the top camera's keypoints from the 5 x 5 cells around each peak; the wrist's whole map
    robot_slot: true  # a heat map of the gripper, which the relative lift reads
    position_swap: [0.0, 0.3]  # 30 % of the wrist camera's position-head inputs from another sample
    wrist_ray: wrist  # the wrist camera's ray to the target, mixed into the 3-D estimate by a gate
    table_lift: top  # the top camera's keypoint of each slot mapped to the table ...
    table_lift_relative: true  # ... relative to the gripper's, which a re-mounted camera moves alike
    robot_window: 13  # the gripper slot's keypoint from 13 x 13 cells (a raised gripper is taller than 5)
    gripper_swap: 0.5  # the lift reads another sample's gripper in a share of the as-rendered samples
