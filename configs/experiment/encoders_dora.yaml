# @package _global_
# Table 4 (paper 003 Table 2b/c): the text encoder fine-tuned with DoRA (the default; the same run as table 1's triplets cell).
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/views_triplets_d${collect.episodes}
policy:
  text:
    mode: dora
  use_bca: true
results:
  table: encoders
  cell:
    text: dora
    tsa: true
    bca: true
