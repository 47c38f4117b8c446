# @package _global_
# Table 2 (paper 002 Table 3): distance-based chunk alignment, resuming at i* + offset, on table 1's
# triplets policy (run `+experiment=views_triplets` first). Sweep: eval.offset=1,2,5,10.
defaults:
  - _ablation
stage: evaluate
workdir: runs/ablations/${policy.name}/views_triplets_d${collect.episodes}
evaluate_dir: ${workdir}/evaluate_chunking_align_o${eval.offset}
eval:
  presets: [clean]
  execution: align
results:
  table: chunking
  cell:
    execution: align
    offset: ${eval.offset}
