# @package _global_
# The focus ACT on gym-aloha's transfer cube (issue 27), collect to evaluate in one command: the main job's policy and
# optimiser with chunks sized for a 50 Hz, 400-step task (ACT's paper uses 100 at 50 Hz with temporal ensembling;
# 50 keeps the decoder's queries, a CPU step's cost, at half that, and ensembling averages across them anyway), trained
# from the cube's masks alone (the dataset has no object positions, so no position teacher: one line says so). The
# evaluation is `clean`; aloha_shift evaluates the same export re-coloured, aloha_lerobot_act LeRobot's own ACT.
defaults:
  - _aloha
stage: all
policy:
  chunk_size: 50
  n_action_steps: 25
fit:
  steps: 8000
  logger: none
  rollout_every: 2000
  rollout_episodes: 10
results:
  cell:
    policy: focus ACT
    steps: ${fit.steps}
    switching: ${eval.switching}  # mask (the default: the mask head says when) or fixed (aloha_fixed_switching)
    execution: ${eval.execution}  # ensemble (ACT's temporal ensembling, the default) or naive (25-step chunks)
