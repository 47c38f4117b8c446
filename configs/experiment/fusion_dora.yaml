# @package _global_
# The fusion table (issue 26): the MiniLM fine-tuned with DoRA (paper 003's setting), TSA and BCA on. See _fusion.yaml.
defaults:
  - _fusion
policy:
  text:
    mode: dora
