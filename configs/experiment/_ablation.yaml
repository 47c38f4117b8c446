# @package _global_
# Shared by every ablation cell (not a cell itself): the CPU scale the results tables were measured at.
# A cell preset names its table and labels (results.*), its workdir and what it changes.
#
# Why these numbers (2-core CPU, no GPU; see README "Results"): the CPU-demo ACT on both cameras, with the
# ResNet-18 trained at the full learning rate (no ImageNet weights can be fetched offline, and at the 1e-5
# meant for a pretrained trunk a random one barely moves).
stage: all
seed: 0
# The data stages are shared by every cell with the same data settings (built once, then reused).
data_workdir: runs/ablations/data/${collect.task}_d${collect.episodes}_aug${triplets.augment.ratio}_s${seed}
name: ${policy.name}
export:
  checkpoints_dir: ${workdir}/checkpoints
collect:
  task: pick_place
  episodes: 75
triplets:
  write: true  # these tables were measured on the views dataset written by stage=triplets
  views_as_episodes: false  # the fit reads the views layout; the second copy only serves lerobot-train
fit:
  steps: 1500
  batch_size: 16
  backbone_lr: 1e-4
  logger: none
eval:
  episodes: 50
  presets: [clean, distractors, table, lighting, camera, all]
  videos: 1
