# @package _global_
# Table 0: what it takes for the default ACT to solve pick_place in distribution (clean). Sweep the
# training budget, the data and the image tokens: fit.steps=..., collect.episodes=..., fit.backbone_lr=...,
# policy.vision.feature_layer=3|4, policy.vision.norm=frozen_bn|group, env.n_distractors=0.., env.height/width.
# Neither folder names env.n_distractors or the image size, nor does the workdir name policy.vision.norm or
# collect.task: a cell that changes them also sets workdir= (and data_workdir= for the data's settings); a
# reused folder made with other settings stops the run with a message, it is never mixed in. At another image
# size, scale the pixel thresholds with the area too (triplets.captions.visible_min_px, segment.min_area_for_jump).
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
    norm: ${policy.vision.norm}
    distractors: ${env.n_distractors}
    image: ${env.height}x${env.width}
    cameras: top+wrist  # a label: say so here (results.cell.cameras=...) when fit.data.cameras changes
