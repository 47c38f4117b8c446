# @package _global_
# aloha_transfer_cube's export rolled out on the same 50 layouts under a visual shift of gym-aloha's own scene
# (eval.env_kwargs.shift=table|lighting|all), or with another chunk execution (eval.execution); evaluation only.
# Table 6's sweeps: eval.env_kwargs.shift=all; eval.env_kwargs.shift=clean eval.execution=naive (table and lighting
# are the env's single shifts).
defaults:
  - aloha_transfer_cube
stage: evaluate
evaluate_dir: ${workdir}/evaluate_${eval.env_kwargs.shift}_${eval.execution}
