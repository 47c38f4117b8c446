# @package _global_
# The shift table (issue 25): every augmentation, and paper 002 §3.2's object embedding as a training signal (a crop
# encoder of the target, contrastive against the target slot's features; models/common/localization.py). Why: the
# localisation diagnostic's per-call records (evaluate/localisation.jsonl) place the 6000-step cell's failures at its
# first call: on `clean` the failed episodes' first grasp estimate is 7.6 cm off (the successful ones' 1.1 cm), the
# top camera's keypoint 20-48 px away on another object, and the estimate never recovers; the failed layouts hold
# 0.42 same-colour distractors on average against 0.13 for the successful ones. The policy finds the colour and
# confuses the shape (cube / cylinder / sphere of one colour, ~8 px wide in the top camera). The contrastive term makes
# crops of two objects of one colour and different shapes each other's negatives, so the slot's features must tell
# them apart; the weight 0.5 puts it at about half the heat-map cross-entropy at the start (both ~3.5-4 nats), our
# choice: the paper gives none. See _shift.yaml.
defaults:
  - _shift
workdir: runs/shift/full_object+photo+geo_objemb${policy.localization.object_embedding_weight}_d${collect.episodes}_s${fit.steps}
policy:
  localization:
    object_embedding_weight: 0.5
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
