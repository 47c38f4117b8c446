# @package _global_
# Table 5: the π-style policy beside ACT on table 3's setting (two_pick_place, mask-head switching). The
# same runs as table 3's `mask` cells (reused). Sweep: policy=act_resnet,pi.
defaults:
  - switching
results:
  table: pi
  cell:
    task: two_pick_place
    policy: ${policy.name}
