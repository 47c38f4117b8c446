# @package _global_
# The baseline: LeRobot's own ACT (its defaults: ResNet-18, chunk 100, the CVAE; no ImageNet weights here), trained by
# `lerobot-train` on aloha_transfer_cube's demonstrations for the same wall time as our fit, beside it (one thread
# each), then rolled out through its own processors and select_action (evaluation/lerobot_policy.py) on the same
# layouts. The masks go first: lerobot gathers every column of the 100 action frames of a sample, the 96 x 128 masks
# included, and converting them was half of its step (5.5 s against 2.75 s a step, one thread, 2-core AMD EPYC);
# its ACT reads no masks, so this is the same data for it.
#   .venv/bin/lerobot-edit-dataset --repo_id local/tabletop --root runs/aloha/collect --new_repo_id local/aloha \
#     --new_root runs/aloha/collect_no_masks --operation.type remove_feature \
#     --operation.feature_names "['ground_truth.masks.top']"
#   OMP_NUM_THREADS=1 .venv/bin/lerobot-train --dataset.repo_id=local/aloha --dataset.root=runs/aloha/collect_no_masks \
#     --policy.type=act --policy.device=cpu --policy.pretrained_backbone_weights=null --policy.push_to_hub=false \
#     --num_workers=0 --wandb.enable=false --output_dir=runs/aloha_lerobot_act
# Table 6's sweep: eval.env_kwargs.shift=clean,all (also table, lighting).
defaults:
  - _aloha
stage: evaluate
checkpoint: runs/aloha_lerobot_act/checkpoints/last/pretrained_model
evaluate_dir: ${workdir}/evaluate_lerobot_act_${eval.env_kwargs.shift}
results:
  cell:
    policy: LeRobot ACT
    switching: '—'  # one instruction; its ACT knows no sub-tasks
    execution: its own  # select_action: 100-step chunks, no ensembling (LeRobot's ACT defaults)
