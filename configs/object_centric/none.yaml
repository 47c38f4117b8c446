# @package _global_
# No object-centric levers: the earlier main job's full-view focus ACT (README table 0), which every preset
# measured before 2026-12-25 pins so that its command keeps reproducing its cell.
