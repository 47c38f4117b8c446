# @package _global_
# Table 4 (paper 003 Table 2b/c): the text encoder absent (no instruction; BCA needs text, so it is off too).
defaults:
  - _ablation
workdir: runs/ablations/${policy.name}/encoders_text_none
policy:
  text:
    mode: none
  use_bca: false
results:
  table: encoders
  cell:
    text: none
    tsa: true
    bca: false
eval:
  presets: [clean, all]
