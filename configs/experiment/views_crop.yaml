# @package _global_
# Table 1: full + object-only crop views.
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_crop_d${collect.episodes}
fit:
  data:
    views: sample
    view_probs: [0.5, 0.0, 0.5]
results:
  table: views
  cell:
    demos: ${collect.episodes}
    views: +crop
