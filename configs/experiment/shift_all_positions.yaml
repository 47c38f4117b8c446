# @package _global_
# The shift table (issue 25): every augmentation, and the decoder reads the estimated object positions only (the
# oracle rung's input, made by the focus backbone's position head from its keypoints alone): appearance then reaches
# the actions only through where the heads say the objects are. See _shift.yaml.
defaults:
  - _shift
workdir: runs/shift/full_object+photo+geo_positions-keypoints_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    tokens: positions
    position_from: keypoints
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
