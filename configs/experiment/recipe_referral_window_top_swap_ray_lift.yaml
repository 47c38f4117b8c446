# @package _global_
# The swap recipe (recipe_referral_window_top_swap.yaml: 2000 demonstrations, 8000 steps, every per-sample
# augmentation, referrals, the top camera's windowed keypoint, the wrist swap, EMA, ensemble execution) with the
# plain table lift of the best 600-demonstration cell (shift_all_referral_window_top_swap_ray_lift.yaml): the gated
# wrist ray (policy.vision.wrist_ray=wrist) and the top camera's keypoint mapped to the table
# (policy.vision.table_lift=top; models.common.focus.TableLift), mixed into the position head's estimate by one gate.
# Why (issue 25, table 1): at 600 demonstrations and 3000 steps the lift took the swap cell from 35/33/26/28/16/15 to
# 41/38/38/37/21/23 and matched this recipe's `clean` and single appearance presets; the second data scale is
# where every earlier lever gained most (table 1's recipe rows). A cell of table 1.
defaults:
  - recipe_referral_window_top_swap
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_raylift_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    wrist_ray: wrist
    table_lift: top
