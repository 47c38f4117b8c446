# @package _global_
# No experiment tracker; DIR/fit/metrics.jsonl and the loss-curve PNG are written either way.
fit:
  logger: none
