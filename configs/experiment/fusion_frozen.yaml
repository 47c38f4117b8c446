# @package _global_
# The fusion table (issue 26): frozen MiniLM features, TSA and BCA on: the main job's defaults, so this cell evaluates
# the main job's export (runs/demo) instead of training it again. See _fusion.yaml.
defaults:
  - _fusion
stage: evaluate
workdir: runs/demo
evaluate_dir: ${workdir}/evaluate_fusion
