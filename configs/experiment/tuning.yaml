# @package _global_
# Table 0: what it takes for the default ACT to solve pick_place in distribution (clean). Sweep the
# training budget, the data and the image tokens: fit.steps=..., collect.episodes=..., fit.backbone_lr=...,
# policy.vision.feature_layer=3|4
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/tuning_d${collect.episodes}_s${fit.steps}_blr${fit.backbone_lr}_l${policy.vision.feature_layer}
eval:
  presets: [clean]
results:
  table: tuning
  cell:
    demos: ${collect.episodes}
    steps: ${fit.steps}
    backbone_lr: ${fit.backbone_lr}
    features: layer${policy.vision.feature_layer}
    cameras: top+wrist  # a label: say so here (results.cell.cameras=...) when fit.data.cameras changes
