# @package _global_
# Table 4 (paper 003 Table 2b/c): the text encoder frozen.
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/encoders_text_frozen
policy:
  text:
    mode: frozen
  use_bca: true
results:
  table: encoders
  cell:
    text: frozen
    tsa: true
    bca: true
eval:
  presets: [clean, all]
