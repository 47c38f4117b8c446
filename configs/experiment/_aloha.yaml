# @package _global_
# Shared by the transfer-cube cells (issue 27: the pipeline, unchanged, on gym-aloha's bimanual world; not a cell
# itself). 50 scripted demonstrations (data/aloha/expert.py) from the top camera at 96 x 128, evaluated in gym-aloha's
# own task (data/aloha/env.py) on 50 layouts it never saw, clean and re-coloured (eval.env_kwargs.shift: table,
# lighting, all; the demonstrations are all clean). Needs `pip install -e .[aloha]`.
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
seed: 0
workdir: runs/aloha
collect:
  world: aloha
  task: transfer_cube
  episodes: 50
env:
  cameras: [top]
eval:
  env_id: data.aloha.env:objmask/AlohaTransferCube-v0
  env_kwargs:
    shift: clean
  episodes: 50
  videos: 2
results:
  table: aloha
  cell:
    demos: ${collect.episodes}
    shift: ${eval.env_kwargs.shift}
