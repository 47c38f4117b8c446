# @package _global_
# The execution table (issue 26; paper 002 Table 3 on the focus ACT): one trained policy, rolled out with each chunk
# execution mode on the same 50 layouts of `clean` and `all` (episodes are seeded by index, so every mode meets the
# same scenes). The policy is the full-view main job's export (`python -m train stage=all workdir=runs/demo_full_view
# object_centric=none`: the main job until it took the object-centric levers on 2026-12-25, in its own folder so
# that this table never reads the new main job's export in runs/demo); another export: workdir=<its pipeline folder>
# results.cell.policy=<its name>. Evaluation only: a cell takes ~2-3 min of rollouts on the 2-core CPU.
# Sweeps: eval.execution=naive,ensemble; eval.execution=align,shift eval.offset=0,1,2,5,10.
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
stage: evaluate
seed: 0
workdir: runs/demo_full_view
evaluate_dir: ${workdir}/evaluate_execution/${eval.execution}_o${eval.offset}
eval:
  episodes: 50
  presets: [clean, all]
  videos: 0
  trajectory_steps: 0
results:
  table: execution
  cell:
    policy: main job
    execution: ${eval.execution}
    # naive and ensemble start every chunk at its first step: the offset does not apply to them
    offset: ${only_if:${eval.execution},naive,'—',${only_if:${eval.execution},ensemble,'—',${eval.offset}}}
