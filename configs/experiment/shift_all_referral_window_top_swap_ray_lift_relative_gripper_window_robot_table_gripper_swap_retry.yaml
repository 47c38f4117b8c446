# @package _global_
# The shift table (issue 25): the main job's levers (the gripper-swap cell,
# shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap.yaml) on demonstrations
# with recorded misses: in 30 % of the episodes the expert closes its first grasp 4-5.5 cm beside the object, then
# reopens, rises and grasps it (collect.retry; data/sim/expert.py), and no training chunk holds a frame of the miss
# itself (keys.EXPERT_MISS). Why: in that cell's failed episodes every grasp call made after the gripper had closed
# away from the target has the estimate at the gripper and the policy never reopens (the 2000-demonstration cell: 56
# calls on `clean`, 178 on `all`, successes 0-1); demonstrations never miss, so nothing ever showed a closed, empty
# gripper beside its object. The same 600 episodes' layouts and expert noise, a miss drawn on a stream of its own.
# See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap
collect:
  retry: 0.3
data_workdir: runs/shift/data/${collect.task}_d${collect.episodes}_x${env.n_distractors}_retry${collect.retry}_s${seed}
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_gripswap${policy.vision.gripper_swap}_retry${collect.retry}_d${collect.episodes}_s${fit.steps}
results:
  cell:
    collect: recorded misses ${collect.retry}
