# @package _global_
# The shift table (issue 25): the swap cell (shift_all_referral_window_top_swap.yaml: every per-sample augmentation,
# referrals, the top-only window, the wrist swap) on demonstrations collected with classical domain randomisation
# (collect.shift=randomised: table colours, lights and small camera jitter from ranges apart from every evaluation
# preset's; data/sim/shifts.py). Why: the swap cells' `camera` failures are 3-D estimates off with both keypoints
# right, the position head mapping a moved top camera's keypoints to the old place. The per-sample `geometric` warp
# moves the keypoints without moving the camera, so it cannot show the head how a re-mounted camera's view relates
# to the table; rendered camera jitter (half the `camera` preset's range) can, the true positions staying its
# targets. Measured (table 1, 2026-12-23): it did not; `camera` 17/50 against 16/50 on clean demonstrations, the
# estimate there 5.0 cm off with both keypoints right. Its data is shift_randomised.yaml's (built once).
# See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap
collect:
  shift: randomised
workdir: runs/shift/full_object+photo+geo_randomised_referral${fit.data.referral}_window_top5_swapw0.3_d${collect.episodes}_s${fit.steps}
results:
  cell:
    collect: randomised
