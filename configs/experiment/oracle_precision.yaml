# @package _global_
# Table 1c (issue 25: how precise must perception be?): the oracle rung of table 1 (true object positions, no pixels;
# 50/50 on every preset) rolled out with every object position it reads moved by eval.oracle_offset_m metres in a
# random horizontal direction, drawn once per object and episode: a constant error, like a perception bias under a
# shift. Beside table 1b's measured 3-D errors, it says how much of each cell's loss its localisation error explains.
# Evaluation only (the oracle cell's export: `.venv/bin/python -m train +experiment=shift_oracle`).
# Sweep: eval.oracle_offset_m=0,0.01,0.02,0.03,0.04,0.06.
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
stage: evaluate
seed: 0
workdir: runs/shift/oracle_none_clean_rFalse_d600_s3000
evaluate_dir: ${workdir}/evaluate_offset_${eval.oracle_offset_m}
eval:
  execution: align  # as the oracle cell of table 1 was measured
  episodes: 50
  presets: [clean]
  videos: 0
  trajectory_steps: 0
  oracle_offset_m: 0.0
results:
  table: oracle_precision
  cell:
    offset_m: ${eval.oracle_offset_m}
