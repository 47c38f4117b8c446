# @package _global_
# Table 0, the π-style policy with late fusion (issue 28): ladder_pi's row (the focus backbone as the prefix's vision
# tower, localisation supervision, the main job's data and steps) with the language model reading the instruction
# alone (policy.language.fusion=late) and frozen, as the CPU ACT's MiniLM is: its hidden states are computed once per
# instruction for the run, and the expert attends to the image tokens, the state token and them side by side. Why:
# the language model reading the image tokens was ~80 % of a π step on the CPU (scripts/bench_pi_profile.py); late
# and frozen, a step costs about what the focus ACT's does. See _ladder.yaml.
defaults:
  - ladder_pi
policy:
  language:
    fusion: late
    mode: frozen
workdir: runs/ladder/pi_late_${results.cell.rung}_d${collect.episodes}_s${fit.steps}_x${env.n_distractors}_lr${fit.lr}
results:
  cell:
    rung: pi late pixels+loc
