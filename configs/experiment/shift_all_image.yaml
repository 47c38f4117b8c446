# @package _global_
# The shift table (issue 25): every augmentation, on demonstrations collected and evaluated at 120x160 instead of
# 96x128. Why: the failed episodes' first estimate lands on a same-colour object of another shape
# (scripts/diagnose_failures.py; README table 1's notes), and a cube, cylinder or sphere is ~8 px wide in the 96x128 top
# camera; 120x160 makes it ~10 (1.56x the pixels, what one fit beside another affords here; 192x256 would be 4x).
# Its own demonstrations (the same seeds, so the same layouts and expert, rendered larger). See _shift.yaml.
defaults:
  - _shift
env:
  height: 120
  width: 160
data_workdir: runs/shift/data/${collect.task}_d${collect.episodes}_x${env.n_distractors}_${results.cell.collect}_${env.height}x${env.width}_s${seed}
workdir: runs/shift/full_object+photo+geo_${env.height}x${env.width}_d${collect.episodes}_s${fit.steps}
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
