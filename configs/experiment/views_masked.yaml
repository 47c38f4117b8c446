# @package _global_
# Table 1: full + masked views (one view per sample, half of them masked).
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_masked_d${collect.episodes}
fit:
  data:
    views: sample
    view_probs: [0.5, 0.5, 0.0]
results:
  table: views
  cell:
    demos: ${collect.episodes}
    views: +masked
