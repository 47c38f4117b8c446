# @package _global_
# Table 5: the π-style policy beside ACT on table 1's setting (triplets, 75 demonstrations). With
# policy=act_resnet this is table 1's triplets run (reused). Sweep: policy=act_resnet,pi.
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_triplets_d${collect.episodes}
results:
  table: pi
  cell:
    task: pick_place
    policy: ${policy.name}
