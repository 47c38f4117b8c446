# @package _global_
# The shift table (issue 25): every augmentation, and the MiniLM fine-tuned with DoRA instead of frozen. Why: the
# failed episodes' first estimate lands on a same-colour object of another shape (scripts/diagnose_failures.py), so
# the policy grounds the instruction's colour and not its shape; in the fusion table (issue 26) DoRA finished 44/50
# clean against the frozen features' 40/50 at the main job's budget, its 6 failures on same-colour layouts. See
# _shift.yaml.
defaults:
  - _shift
workdir: runs/shift/full_object+photo+geo_text${policy.text.mode}_d${collect.episodes}_s${fit.steps}
policy:
  text:
    mode: dora
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
