# @package _global_
# The shift table (issue 25): the main job's levers (the gripper-swap cell,
# shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap.yaml) on demonstrations
# of which half have a look-alike layout: one distractor takes the colour of the named object of its kind (the
# target's, or the receptacle's for a receptacle) and keeps another shape (collect.lookalikes; data/sim/tasks.py:
# add_lookalike). Why: every `clean` failure of that cell and of the strong recipe was on a look-alike layout (the
# 600-demonstration cell: 32 of the 35 layouts without one succeed, 9 of 11 with a same-colour object, 0 of 4 with a
# same-colour receptacle), such layouts are a quarter of the demonstrations for an object and a fifteenth for a
# receptacle, and colour alone imitates the rest. Referrals that name the look-alikes on the draw's own layouts
# (shift_..._gripper_swap_lookalikes.yaml) found too few of them: 0 of 4 again, and slower learning. The same 600
# episodes' layouts, expert noise and looks otherwise; the recolouring is drawn on a stream of its own. The
# evaluation's layouts are the draw's own. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap
collect:
  lookalikes: 0.5
data_workdir: runs/shift/data/${collect.task}_d${collect.episodes}_x${env.n_distractors}_lookalikes${collect.lookalikes}_s${seed}
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_gripswap${policy.vision.gripper_swap}_lookalikes${collect.lookalikes}_d${collect.episodes}_s${fit.steps}
results:
  cell:
    collect: look-alike layouts ${collect.lookalikes}
