# @package _global_
# Table 4: bidirectional cross-attention between visual and text tokens off (text with DoRA, TSA on).
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/encoders_no_bca
policy:
  use_bca: false
results:
  table: encoders
  cell:
    text: dora
    tsa: true
    bca: false
eval:
  presets: [clean, all]
