# @package _global_
# The recipe under shift (recipe_referral_window_top_swap.yaml: 2000 demonstrations, 8000 steps) on domain-randomised
# demonstrations: the second data scale of shift_all_referral_window_top_swap_randomised.yaml, which says why. Planned,
# not run: at 600 demonstrations the randomised data moved `camera` by +0.02 [-0.16, +0.20] and cost `clean` -0.14
# (table 1, 2026-12-23), so this cell is a poor bet before the top camera's swap is tried. A cell of table 1.
defaults:
  - recipe_referral_window_top_swap
collect:
  shift: randomised
workdir: runs/shift/full_object+photo+geo_randomised_referral${fit.data.referral}_window_top5_swapw0.3_d${collect.episodes}_s${fit.steps}
results:
  cell:
    collect: randomised
