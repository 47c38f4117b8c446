# @package _global_
# The fusion table (issue 26): the bidirectional cross-attention between visual and text tokens off (frozen text, TSA
# on): the instruction then reaches the policy through FiLM in the focus backbone and its tokens in the encoder only.
# See _fusion.yaml.
defaults:
  - _fusion
policy:
  use_bca: false
