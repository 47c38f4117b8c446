# @package _global_
# The fusion table (issue 26): the focus backbone's temperature-scaled spatial attention off (frozen text, BCA on).
# See _fusion.yaml.
defaults:
  - _fusion
policy:
  vision:
    use_tsa: false
