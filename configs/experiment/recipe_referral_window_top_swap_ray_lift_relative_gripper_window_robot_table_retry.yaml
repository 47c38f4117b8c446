# @package _global_
# The robot-table recipe (recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table.yaml: 2000
# demonstrations, 8000 steps, EMA, ensemble execution; table 1's best 2000-demonstration cell, 41/42/44/42/42/34) on
# demonstrations with recorded misses: in 30 % of the episodes the expert closes its first grasp 4-5.5 cm beside the
# object, then reopens, rises and grasps it (collect.retry; data/sim/expert.py), and no training chunk holds a frame
# of the miss (keys.EXPERT_MISS). Why: in that recipe's failures every grasp call after the gripper closed away from
# the target has the estimate at the gripper, and the policy never reopens (56 calls on `clean`, 178 on `all`,
# successes 0-1); no demonstration ever showed a closed, empty gripper beside its object. A cell of table 1.
defaults:
  - recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table
collect:
  retry: 0.3
data_workdir: runs/shift/data/${collect.task}_d${collect.episodes}_x${env.n_distractors}_retry${collect.retry}_s${seed}
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_retry${collect.retry}_d${collect.episodes}_s${fit.steps}
results:
  cell:
    collect: recorded misses ${collect.retry}
