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
  # fixed: the scripted expert's mean sub-task lengths on this family (grasp, place, grasp, place):
  # 32.6, 31.6, 32.7, 34.2 control steps over 20 expert episodes (seed 0, attempts 0-19, noise 1.0).
  # Empty under switching=mask, which refuses steps_per_subtask rather than ignore it.
  policy_opts: ${only_if:${eval.switching},fixed,{steps_per_subtask:[33, 32, 33, 34]},{}}
results:
  table: switching
  cell:
    policy: ${policy.name}
    switching: ${eval.switching}
