# @package _global_
# The switching table (issue 26): the mask head's completion checker moves on after `completion_n` consecutive
# executed actions whose invalid probability is above `completion_threshold` (paper 003 §4.3). The defaults (3, 0.75)
# and one sweep of each: eval.policy_opts.completion_threshold=0.5,0.9 and eval.policy_opts.completion_n=1,5.
defaults:
  - _switching
evaluate_dir: ${workdir}/evaluate_switching/mask_t${eval.policy_opts.completion_threshold}_n${eval.policy_opts.completion_n}
eval:
  switching: mask
  policy_opts:
    completion_n: 3
    completion_threshold: 0.75
results:
  cell:
    threshold: ${eval.policy_opts.completion_threshold}
    window: ${eval.policy_opts.completion_n}
    steps: —
