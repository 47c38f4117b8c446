# @package _global_
# Shared by the cells of the fusion table (issue 26: paper 003 Table 2b/c re-made on the focus ACT; not a cell itself).
# The main job's policy, data and budget (stage=all's defaults: 600 demonstrations with 3 distractors, so the named
# object must be grounded from the instruction; 3000 steps, batch 32, lr 1e-3); what changes per cell is how the
# instruction reaches the policy: the text encoder (frozen MiniLM features, DoRA-adapted, or no instruction at all),
# the focus backbone's temperature-scaled spatial attention (TSA), and the bidirectional cross-attention between
# visual and text tokens (BCA). The cells train on the main job's data (runs/demo: `bash scripts/setup.sh`, or
# `python -m train stage=all workdir=runs/demo`; the data do not depend on the policy's levers); the full-view main
# job's export is the frozen / TSA / BCA cell (fusion_frozen.yaml).
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
stage: all
seed: 0
data_workdir: runs/demo
workdir: runs/fusion/text_${policy.text.mode}_tsa${policy.vision.use_tsa}_bca${policy.use_bca}
name: ${policy.name}
export:
  checkpoints_dir: ${workdir}/checkpoints
fit:
  logger: none
  rollout_every: 1000
  rollout_presets: [clean]
eval:
  execution: ensemble  # the execution table's default (issue 26); pinned so the commands keep reproducing the cells
  episodes: 50
  presets: [clean, all]
  videos: 0
results:
  table: fusion
  cell:
    text: ${policy.text.mode}
    tsa: ${policy.vision.use_tsa}
    bca: ${policy.use_bca}
