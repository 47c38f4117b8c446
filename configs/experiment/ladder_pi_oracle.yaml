# @package _global_
# Table 0, π's first rung (issue 28): the late-fusion π (ladder_pi_late.yaml) fed the sub-task's true object positions
# as its prefix's image tokens, no pixels, as ACT's oracle rung (ladder_oracle.yaml). Why: it places a π failure in
# perception or in the flow head and its execution; privileged, for diagnosis only. See _ladder.yaml.
defaults:
  - ladder_pi_late
policy:
  vision:
    backbone: oracle
  localization:
    enabled: false  # nothing to localise: the positions are given
workdir: runs/ladder/pi_late_${results.cell.rung}_d${collect.episodes}_s${fit.steps}_x${env.n_distractors}_lr${fit.lr}
results:
  cell:
    rung: pi late oracle
    backbone: oracle
    localisation: false
    views: none
    shift: none
