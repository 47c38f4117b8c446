# @package _global_
# Shared by the cells of the sub-task switching table (issue 26: paper 003 Table 2d re-made on the focus ACT; not a
# cell itself). One trained policy on the 4-sub-task family, rolled out on the same 50 clean layouts with each way of
# moving on to the next sub-task. The policy: the main job's recipe on two_pick_place (train it once with
# `python -m train stage=all workdir=runs/two_pick_place collect.task=two_pick_place eval.task=two_pick_place
# collect.episodes=400 fit.steps=4000 object_centric=none`: 1600 sub-tasks, as many as the main job's 800 pick-and-places make twice).
# Evaluation only: a cell takes a few minutes of rollouts on the 2-core CPU.
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
stage: evaluate
seed: 0
workdir: runs/two_pick_place
evaluate_dir: ${workdir}/evaluate_switching/${eval.switching}  # each cell names its own
eval:
  task: two_pick_place
  episodes: 50
  presets: [clean]
  videos: 0
  trajectory_steps: 0
results:
  table: switching_focus
  cell:
    policy: main job (two_pick_place)
    switching: ${eval.switching}
