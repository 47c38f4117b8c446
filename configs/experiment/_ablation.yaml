# @package _global_
# Shared by every ablation cell of tables 1-5 and table 0's ResNet-18 rows (not a cell itself): the CPU scale
# and the settings those tables were measured with, pinned here so their commands keep reproducing them after
# the defaults moved on (issue 17): the ResNet-18 ACT (policy=act_resnet), chunks padded at the episode end,
# sampled training views, no random shift, chunk alignment over the whole chunk, the main job's old sizes.
#
# Why these numbers (2-core CPU, no GPU; see README "Results"): the CPU-demo ACT on both cameras, with the
# ResNet-18 trained at the full learning rate (no ImageNet weights can be fetched offline, and at the 1e-5
# meant for a pretrained trunk a random one barely moves).
defaults:
  - override /policy: act_resnet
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
  lr: 1e-4
  warmup_steps: 100
  backbone_lr: 1e-4
  logger: none
  data:
    views: sample  # the training set's default; the main job trains on full views only
    pad_at: episode
    shift_pad: 0
eval:
  # Measured with align execution (offset 2), the default until the execution table (issue 26) made it ensemble:
  # pinned, so that the cells' commands keep reproducing them.
  execution: align
  align_window: null
  episodes: 50
  presets: [clean, distractors, table, lighting, camera, all]
  videos: 1
