# @package _global_
# Table 0: what it takes for the default ACT to solve pick_place in distribution (clean). Sweep the
# training budget and the data: fit.steps=..., collect.episodes=..., fit.backbone_lr=...
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/tuning_d${collect.episodes}_s${fit.steps}_blr${fit.backbone_lr}
eval:
  presets: [clean]
results:
  table: tuning
  cell:
    demos: ${collect.episodes}
    steps: ${fit.steps}
    backbone_lr: ${fit.backbone_lr}
    cameras: top+wrist  # a label: say so here (results.cell.cameras=...) when fit.data.cameras changes
