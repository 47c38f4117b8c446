# @package _global_
# The fusion table (issue 26): no instruction at all (BCA needs text, so it is off too): with 3 look-alike distractors
# the policy must guess which object the task names. See _fusion.yaml.
defaults:
  - _fusion
policy:
  text:
    mode: none
  use_bca: false
