# @package _global_
# Table 0, the late-fusion π (ladder_pi_late.yaml) with the main job's focus settings (configs/policy/act.yaml): half
# the training samples' position tokens made from the true positions (vision.position_teacher=0.5) and the position
# head reading the robot state (vision.position_state). Why: the focus ACT's rungs learn with them, and ladder_pi's row
# compared π without them against an ACT with them (issue 28). See _ladder.yaml.
defaults:
  - ladder_pi_late
policy:
  vision:
    position_teacher: 0.5
    position_state: true
workdir: runs/ladder/pi_late_${results.cell.rung}_d${collect.episodes}_s${fit.steps}_x${env.n_distractors}_lr${fit.lr}_t${policy.vision.position_teacher}_st${policy.vision.position_state}
results:
  cell:
    teacher: ${policy.vision.position_teacher}
    state: ${policy.vision.position_state}
