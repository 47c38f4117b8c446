# @package _global_
# Table 4: temperature-scaled spatial attention off (text with DoRA and BCA on).
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/encoders_no_tsa
policy:
  vision:
    use_tsa: false
results:
  table: encoders
  cell:
    text: dora
    tsa: false
    bca: true
eval:
  presets: [clean, all]
