# @package _global_
# Table 1: the triplets plus object-level appearance augmentation (one augmented copy per two episodes).
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_triplets_aug_d${collect.episodes}
triplets:
  augment:
    ratio: 0.5
fit:
  data:
    views: sample
    view_probs: [0.5, 0.25, 0.25]
results:
  table: views
  cell:
    demos: ${collect.episodes}
    views: triplets+aug
