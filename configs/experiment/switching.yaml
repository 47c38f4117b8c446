# @package _global_
# Table 3 (paper 003 Table 2d): the mask-head completion checker vs a fixed number of steps per sub-task,
# on the 4-sub-task family. One policy per policy name, evaluated twice. Sweep: eval.switching=mask,fixed.
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/two_pick_place_d${collect.episodes}
evaluate_dir: ${workdir}/evaluate_${eval.switching}
collect:
  task: two_pick_place
eval:
  task: two_pick_place
  presets: [clean, all]
  switching: mask
  policy_opts:
    # fixed: the scripted expert's mean sub-task lengths on this family (grasp, place, grasp, place),
    # measured from the 75 demonstrations' sub-task labels (README "Results").
    steps_per_subtask: [30, 35, 30, 35]
results:
  table: switching
  cell:
    policy: ${policy.name}
    switching: ${eval.switching}
