# @package _global_
# The switching table (issue 26): fixed-time switching, after the demonstrations' mean sub-task length
# (per sub-task: grasp, place, grasp, place; the 400 demonstrations' segments average 31.8, 30.6, 33.5, 33.5 steps).
defaults:
  - _switching
evaluate_dir: ${workdir}/evaluate_switching/fixed_mean
eval:
  switching: fixed
  policy_opts:
    steps_per_subtask: [32, 31, 34, 34]
results:
  cell:
    threshold: —
    window: —
    steps: mean
