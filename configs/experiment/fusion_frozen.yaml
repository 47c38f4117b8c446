# @package _global_
# The fusion table (issue 26): frozen MiniLM features, TSA and BCA on: the full-view main job's defaults, so this cell
# evaluates that job's export instead of training it again. Since the main job took the object-centric levers
# (2026-12-25) that job is `python -m train stage=all workdir=runs/demo_full_view object_centric=none` (its own
# folder, so that this evaluation never reads the new main job's export in runs/demo). See _fusion.yaml.
defaults:
  - _fusion
stage: evaluate
workdir: runs/demo_full_view
evaluate_dir: ${workdir}/evaluate_fusion
