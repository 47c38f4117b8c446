# @package _global_
# The robot-table recipe (recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table.yaml: 2000
# demonstrations, 8000 steps, EMA, ensemble execution) with referrals that name the look-alikes. Why (issue 25,
# table 1): every one of that recipe's `clean` failures was a look-alike's. Of the 50 layouts, the 35 without a
# same-colour object or receptacle beside the named ones gave 34 successes, the 12 with a same-colour object 7
# (3 grasps of the wrong object), and the 4 with a same-colour receptacle none (3 placed on the other receptacle):
# the referrals named other objects in place of the target only, never a receptacle, and a uniform draw named a
# look-alike in under a tenth of them (47 of 624 referral samples on 100 of the 600-demonstration episodes).
# `referral_related`: a place's referrals also name the other receptacles of its instruction's kind;
# `referral_lookalikes` 1.0: a sub-task with a same-colour stand-in names that one in every referral (the other
# sub-tasks, about four fifths of the frames, keep naming other colours, which the backbone already reads: 0.93-0.97);
# `lookalike_repeat` 3: those sub-tasks' frames are drawn three times per epoch, so about two fifths of the samples
# hold a look-alike (about a fifth before). On those 100 episodes that makes 231 look-alike referrals of 740 (47 of
# 624 before). Three levers in one cell, as one: each is a way to show the look-alikes more often, and the cell's
# per-layout split (look-alike layouts against the others) says whether that paid. A cell of table 1.
defaults:
  - recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_related_alike${fit.data.referral_lookalikes}_x${fit.data.lookalike_repeat}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_d${collect.episodes}_s${fit.steps}
fit:
  data:
    referral_related: true
    referral_lookalikes: 1.0
    lookalike_repeat: 3
