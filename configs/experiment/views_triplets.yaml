# @package _global_
# Table 1: the full triplets (full, masked, crop), the pipeline's default supervision.
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_triplets_d${collect.episodes}
fit:
  data:
    views: sample
    view_probs: [0.5, 0.25, 0.25]
results:
  table: views
  cell:
    demos: ${collect.episodes}
    views: triplets
