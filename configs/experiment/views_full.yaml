# @package _global_
# Table 1 (paper 002 Table 2): ACT trained on the full views only.
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_full_d${collect.episodes}
fit:
  data:
    views: full
results:
  table: views
  cell:
    demos: ${collect.episodes}
    views: full
