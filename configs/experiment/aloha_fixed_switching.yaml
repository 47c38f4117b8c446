# @package _global_
# Diagnosis of aloha_transfer_cube's export: the same rollouts with the sub-task switched on the demonstrations'
# own clock (180 steps of grasping, then the hand-over: data/aloha/expert.py LIFT_AT) instead of the mask head, so a
# failure that stays is the policy's grasp, not a premature switch. Table 6: eval.env_kwargs.shift=clean.
defaults:
  - aloha_shift
evaluate_dir: ${workdir}/evaluate_fixed_${eval.env_kwargs.shift}
eval:
  switching: fixed
  policy_opts:
    steps_per_subtask: [180, 220]
