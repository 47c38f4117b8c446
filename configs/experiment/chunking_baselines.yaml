# @package _global_
# Table 2 (paper 002 Table 3): naive chunk execution and temporal ensembling, on table 1's triplets policy
# (run `+experiment=views_triplets` first). Sweep: eval.execution=naive,ensemble.
defaults:
  - _ablation
stage: evaluate
workdir: runs/ablations/${policy.name}/views_triplets_d${collect.episodes}
evaluate_dir: ${workdir}/evaluate_chunking_${eval.execution}
eval:
  presets: [clean]
  execution: naive
results:
  table: chunking
  cell:
    execution: ${eval.execution}
    offset: "—"  # the offset only applies to align
