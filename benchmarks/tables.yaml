# The README's result tables (evaluation/report.py renders them from benchmarks/results/<name>.json).
# Per table: name (its JSON file), title, source (the paper table it reproduces), rows (the label keys shown as the
# first columns), columns (header, metric: success | steps | jump | within | jump_ratio | jerk | plan_done |
# false_switches | subtask:<i> | loc_px:<camera> | loc_cm:<slot>[@<sub-task kind>], preset),
# order (per label key, the order rows appear in; others follow, sorted), planned (every cell the reproduce
# commands make, as its row labels: a planned cell missing from the JSON shows as "not run"; tests/train/
# test_experiments.py composes the commands and checks this list), reproduce (the commands), notes (prose).
# Optional: results (the JSON it reads when another table's, e.g. a per-preset view of its cells: then `planned` lists
# the cells shown), per_preset (one row per cell and preset), history (shown collapsed under "History").

- name: ladder
  title: '0. The ladder: true object positions, then pixels with localisation supervision, then pixels alone'
  source: 'issue 17: is a failure in the pipeline or in perception?'
  rows: [rung, backbone, localisation, views, shift, teacher, state, lr, demos, steps, distractors, euler]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: grasp sub-task (clean), metric: subtask:0, preset: clean}
    - {header: steps to success, metric: steps, preset: clean}
    - {header: distractors, metric: success, preset: distractors}
    - {header: table, metric: success, preset: table}
    - {header: lighting, metric: success, preset: lighting}
    - {header: camera, metric: success, preset: camera}
    - {header: all, metric: success, preset: all}
  order:
    rung: [oracle, pixels+loc, pixels, pi pixels+loc, pi late oracle, pi late pixels+loc]
  planned:
    - [oracle, oracle, false, none, none, none, none, 0.0003, 400, 6000, 3, none]
    - [pixels+loc, focus, true, full, 4, 0.0, false, 0.0003, 400, 6000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, false, 0.0003, 400, 6000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, false, 0.0003, 400, 3000, 3, none]
    - [pixels, focus, false, full, 0, 0.0, false, 0.0003, 400, 3000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, true, 0.0003, 400, 3000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 400, 3000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 400, 6000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 600, 3000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 1000, 6000, 3, none]
    - [pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 2000, 8000, 3, none]
    - [pi pixels+loc, focus, true, full, 0, none, none, 0.001, 600, 3000, 3, 10]
    - [pi late oracle, oracle, false, none, none, none, none, 0.001, 600, 3000, 3, 10]
    - [pi late pixels+loc, focus, true, full, 0, none, none, 0.001, 600, 3000, 3, 10]
    - [pi late pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 600, 3000, 3, 10]
    - [pi late pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 600, 3000, 3, 1]
    - [pi late pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 600, 3000, 3, 2]
    - [pi late pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 600, 3000, 3, 5]
    - [pi late pixels+loc, focus, true, full, 0, 0.5, true, 0.001, 600, 3000, 3, 20]
  reproduce:
    - .venv/bin/python -m train -m +experiment=ladder_oracle,ladder_pixels_loc collect.episodes=400 fit.steps=6000 fit.lr=0.0003 policy.vision.position_state=false
    - .venv/bin/python -m train -m +experiment=ladder_pixels_loc collect.episodes=400 fit.steps=6000 fit.data.shift_pad=4 policy.vision.position_teacher=0.0 fit.lr=0.0003 policy.vision.position_state=false
    - .venv/bin/python -m train -m +experiment=ladder_pixels_loc,ladder_pixels collect.episodes=400 fit.steps=3000 fit.lr=0.0003 policy.vision.position_state=false
    - .venv/bin/python -m train -m +experiment=ladder_pixels_loc collect.episodes=400 fit.steps=3000 fit.lr=0.0003
    - .venv/bin/python -m train -m +experiment=ladder_pixels_loc collect.episodes=400 fit.steps=3000
    - .venv/bin/python -m train -m +experiment=ladder_recipe collect.episodes=400 fit.steps=6000 fit.ema_decay=0 export.use_ema=false
    - .venv/bin/python -m train -m +experiment=ladder_pixels_loc collect.episodes=600 fit.steps=3000
    - .venv/bin/python -m train -m +experiment=ladder_recipe collect.episodes=1000 fit.steps=6000 fit.ema_decay=0 export.use_ema=false
    - .venv/bin/python -m train -m +experiment=ladder_recipe
    - .venv/bin/python -m train -m +experiment=ladder_pi collect.episodes=600
    - .venv/bin/python -m train -m +experiment=ladder_pi_late collect.episodes=600
    - .venv/bin/python -m train -m +experiment=ladder_pi_oracle collect.episodes=600
    - .venv/bin/python -m train -m +experiment=ladder_pi_late_teacher collect.episodes=600
    - .venv/bin/python -m train -m +experiment=ladder_pi_late_teacher collect.episodes=600 stage=evaluate eval.flow_steps=1,2,5,20
  notes: >-
    The CPU ACT (configs/policy/act.yaml: dim 128, no VAE, frozen MiniLM, mask head; batch 32) on `pick_place` among
    3 distractors, 400 to 2000 demonstrations (`demos`), evaluated on 50 `clean` layouts it never saw. `oracle`: the
    policy reads the sub-task's true object positions (no pixels); if it fails, the bug is in the data, actions,
    chunking or evaluation. `pixels+loc`: the focus backbone (a GroupNorm conv net with FiLM from the instruction,
    heat maps, keypoints and position tokens; models/common/focus.py) whose heat maps learn the segment masks and
    whose position head learns `ground_truth.object_positions` in training; nothing privileged at run time.
    `pixels`: the same network without that supervision. `pi pixels+loc`: the π-style policy (policy=pi) with the
    focus backbone as its prefix's vision tower and the same supervision (no position teacher or state input:
    `none`); `pi late pixels+loc`: the same with `policy.language.fusion=late` and the language model frozen (it
    reads the instruction alone, once per instruction for the run; the expert attends to the image tokens beside
    its hidden states); with `teacher` 0.5 and `state` true it takes the ACT rungs' position teacher and state input
    (`+experiment=ladder_pi_late_teacher`); `pi late oracle`: that π fed the true object positions as its prefix's
    image tokens, no pixels (`+experiment=ladder_pi_oracle`, π's first rung). `views`: the training views (full frames; `none`: no pixels). `shift`: the random shift of the training
    images in pixels. `teacher`: the share of training samples whose position tokens are made from the true
    positions instead of the estimate (`policy.vision.position_teacher`). `state`: the position head also reads the
    robot state, which places the wrist camera (`policy.vision.position_state`). `lr`: `fit.lr` (warm-up 200 steps,
    then cosine). Closed-loop success on 20 of the same layouts every 1000 steps is in each run's fit/rollouts.jsonl
    (and the issue notes). The 6000-step cells ran two at a time with one thread each (hence ~70-80 samples/s; alone
    with 2 threads the focus ACT trained at 100-155). The 2000-demonstration, 8000-step cell (`+experiment=ladder_recipe`)
    also exports an EMA of the weights (decay 0.999); every other cell exports the raw weights. **Late fusion lifts π** (2026-12-22, 1 thread beside
    another run, AMD EPYC: 62 samples/s, 25.7 min of training steps against joint fusion's 55 min at 29): `pi late
    pixels+loc` 31/50 against π0's joint fusion's 24/50 (+0.14 [-0.05, +0.32]), still under the focus ACT's 40/50 on
    the same data and steps (-0.18 [-0.34, -0.00]); its rollouts 2 -> 10 /20 at steps 1000 / 2000 (joint: 1 -> 4).
    **π's oracle rung places the gap in perception**: fed the true positions (`pi late oracle`, same data and steps,
    228 samples/s, 7.0 min of training steps) it is 50/50, its rollouts 16 -> 20 /20 at steps 1000 / 2000: the flow
    head, the mask head and their execution are not what costs π the 19 layouts. **With ACT's position teacher and
    state input it is level with ACT at the same training time** (`teacher 0.5`, `state` true,
    `+experiment=ladder_pi_late_teacher`, 2 threads alone: 146 samples/s, 11.0 min of training steps against the focus
    ACT's 11.5 at 139): 38/50 against ACT's 40/50 (-0.04 [-0.20, +0.12]), without them 31/50 (+0.14 [-0.04, +0.31]),
    π0's joint fusion 24/50 (+0.28 [+0.09, +0.44]); rollouts 3 -> 12 /20 at steps 1000 / 2000. It first read 35/50:
    the evaluation drew π's flow noise from whatever state torch's generator was in, so two workers and one gave
    different episodes; since 2026-12-22 every episode seeds it from its own seed (evaluation/rollout.py), and the
    row is that re-evaluation (the other π rows predate it). **Under shift π fails as the full-view ACT does**
    (evaluation only, the same export): 27/10/6/12/2 of 50 on distractors / table / lighting / camera / all, against
    the main job's focus ACT export's 33/17/11/27/7 (table 1, `full` `none`; `camera` -0.30 [-0.46, -0.11], the
    others -0.10 to -0.14 within the intervals): neither was trained with the object-centric levers of table 1.
    **The number of Euler steps does not matter** (`euler`: the flow head integrated in 1 / 2 / 5 / 20 steps instead
    of the export's 10, `eval.flow_steps`, evaluation only; 2026-12-23, one thread beside a training run on the
    slower AMD EPYC): 36 / 41 / 39 / 37 of 50 on the same 50 layouts, where the export they evaluate gave 36/50 at its
    own 10 steps (2 against 10: +0.10 [-0.07, +0.26]; 1 against 10: +0.00). That export is a re-run of the 10-step
    row's command on the same 600 demonstrations (`data_workdir=runs/shift/data/pick_place_d600_x3_clean_s0`, the
    shift table's copy of them; 1 thread beside another run: 40 samples/s, 40.0 min of training steps, rollouts 5 ->
    8 /20 at steps 1000 / 2000): 36/50 against the row's 38/50, so run to run the row moves by a few episodes, as
    much as the steps do. The row keeps the 2026-12-22 export (its shift presets were measured on it). The oracle
    rung had already placed π's loss in perception, not in the flow head; a scripted expert's chunks are close to
    one mode, and the velocity field is nearly straight: one or two steps integrate it (a chunk prediction takes 28-33 ms
    at 1-2 steps against 85 at 10 and 129 at 20, one thread, evaluation's forward_latency_s). The default stays at 10 (π0's) until a multi-modal dataset
    says otherwise; 41/50 at 2 steps is the best of five evaluations, not a measured gain over 36-39.

- name: shift
  title: '1. Object-centric views and augmentation under visual shift (paper 002, Table 2, on the focus ACT)'
  source: 'issue 25: does object-centric supervision buy robustness?'
  rows: [views, augment, collect, robot, reads, position_weight, object_embedding, text, image, referral, window, swap, ray, demos, steps]
  columns:
    - {header: clean, metric: success, preset: clean}
    - {header: distractors, metric: success, preset: distractors}
    - {header: table, metric: success, preset: table}
    - {header: lighting, metric: success, preset: lighting}
    - {header: camera, metric: success, preset: camera}
    - {header: all, metric: success, preset: all}
    - {header: 'top px (all)', metric: 'loc_px:top', preset: all}
  order:
    views: [oracle, full, +masked, +crop, triplets]
    augment: [none, object, photo+geo, object+photo+geo, object+lookalikes+photo+geo, object+robot table+photo+geo]
    collect: [clean, randomised, recorded misses 0.3, look-alike layouts 0.5]
  planned:
    - [oracle, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, wrist 0.3, none, 600, 3000]
    - [+masked, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [+crop, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [triplets, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [triplets, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, none, randomised, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 6000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 2000, 14000]
    - [full, object+photo+geo, clean, false, positions/keypoints, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 5.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.5, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, dora, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 120x160, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+lookalikes+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+lookalikes+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 6000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, 0, 0.0, none, 600, 6000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, 5, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, 5, 0.0, none, 2000, 8000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, 0.0, none, 2000, 8000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, both 0.3, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist precision, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift, 600, 6000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift from the gripper, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 600, 3000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 600, 3000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+robot table+photo+geo, recorded misses 0.3, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5 + related + look-alikes 1.0 x3, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+robot table+photo+geo, look-alike layouts 0.5, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift plain and from the gripper, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift plain and from the gripper with gripper jitter 0.3, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, both 0.3, wrist, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 2000, 8000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift, 2000, 8000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 2000, 8000]
    - [full, object+robot table+photo+geo, recorded misses 0.3, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 2000, 8000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5 + related + look-alikes 1.0 x3, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 2000, 8000]
    - [full, object+photo+geo, randomised, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 600, 3000]
    - [full, object+photo+geo, randomised, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 2000, 8000]
  reproduce:
    - .venv/bin/python -m train -m +experiment=shift_oracle,shift_full,shift_masked,shift_crop,shift_triplets,shift_object,shift_photo_geo,shift_all,shift_triplets_all,shift_all_robot,shift_randomised,shift_all_positions,shift_all_position_weight,shift_all_object_embedding,shift_all_dora,shift_all_image,shift_all_lookalikes,shift_all_referral,shift_all_referral_window,shift_all_referral_window_top,shift_all_referral_window_top_swap,shift_all_referral_window_top_swap_robot,shift_full_swap,shift_all_referral_window_top_swap_randomised,shift_all_referral_window_top_swap_both,shift_all_referral_window_top_swap_ray,shift_all_referral_window_top_swap_ray_precision,shift_all_referral_window_top_swap_ray_lift,shift_all_referral_window_top_swap_ray_lift_relative,shift_all_referral_window_top_swap_ray_lift_relative_gripper_window,shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table,shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap,shift_all_referral_window_top_swap_ray_lift_both,shift_all_referral_window_top_swap_ray_lift_both_jitter,shift_all_referral_window_top_swap_both_ray
    - .venv/bin/python -m train -m +experiment=shift_all_referral fit.steps=6000
    - .venv/bin/python -m train -m +experiment=shift_all_lookalikes fit.steps=6000
    - .venv/bin/python -m train -m +experiment=shift_all fit.steps=6000
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift fit.steps=6000
    - .venv/bin/python -m train -m +experiment=recipe
    - .venv/bin/python -m train -m +experiment=recipe_referral_window
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_retry
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_retry
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_lookalikes
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_lookalikes
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_lookalike_layouts
    - .venv/bin/python -m train -m +experiment=recipe_randomised
  notes: |-
    The full-view main job's policy (the focus ACT with localisation supervision, configs/policy/act.yaml, with `object_centric=none`: the main job until it took this table's levers on 2026-12-25), data (600 `pick_place` demonstrations among 3 distractors) and budget (3000 steps, batch 32, lr 1e-3) unless a row says otherwise; per cell what the training samples look like. No training sample is rendered under a preset or reads its values. Every cell is evaluated on the same 50 layouts per preset, with align execution (offset 2, the default when they ran).

    <details><summary>What the row settings mean</summary>

    - `views`: full frames only; `+masked` / `+crop`: half the samples show paper 002's masked view (only the sub-task's objects kept) or its object crop instead; `triplets`: full / masked / crop drawn 0.5 / 0.25 / 0.25 per sample; `oracle`: the true object positions, no pixels (the ladder's first rung: it bounds what perception costs on each preset).
    - `augment` (`fit.data.augment`, data/triplets/sample_augment.py, each operation on half the training samples): `object` = the background (table, sky, distractors) replaced by a procedural one around the relevant objects and the robot, the table recoloured with its shading kept, the distractors recoloured away from the target's hue; `photo+geo` = exposure, contrast, white balance and a light gradient, and a small rotation / scale / shift / perspective per camera with the focus masks moved alike; `lookalikes` = the other objects of another shape and colour painted in the target's colour, kept through `background` and `distractors`; `robot table` = half of the `table` recolours in the robot's own colour, its mean over the frame's robot mask (`fit.data.augment.robot_table=0.5`), so that the gripper slot sees the gripper on a table of its tone.
    - `collect`: `clean` = the training look; `randomised` = classical domain randomisation in collect (table colour, light, small camera jitter from ranges apart from every preset's).
    - `robot`: the focus backbone's gripper slot (`policy.vision.robot_slot`: a heat map trained on the gripper's mask pixels, whose keypoint, with the robot state, tells the position head where a camera looks).
    - `reads`: what the decoder reads from the cameras / what the position head reads; `position_weight`: the 3-D head's loss weight; `object_embedding`: paper 002's object embedding loss weight (a crop encoder of the target, contrastive against the target slot's features); `text`: frozen MiniLM features or DoRA-adapted; `image`: the cameras' size in collect, fit and evaluation.
    - `referral` (`fit.data.referral`): the share of samples that also name another object of the scene, whose masks train the heat maps under that instruction in one more backbone pass; `window` (`policy.vision.peak_window`): the keypoints are the soft-argmax of the 5 x 5 heat-map cells around each map's peak (0 = the whole map); `top 5`: on the top camera only (a list, one per camera: `[5, 0]`).
    - `top px (all)`: the focus backbone's target keypoint, median pixel error against the true mask centroid in the top camera on `all` (in brackets: share of policy calls 8 px or more off; evaluation/localisation.py).

    </details>

    **What moved which preset** (2026-12-21; differences with Newcombe 95 % intervals, against `full / none` unless named):

    - **The oracle is 50/50 on every preset**, so every loss under shift is perception.
    - **Augmentation moves the preset it targets.** Photometric + geometric moved `lighting` (+0.30 [+0.11, +0.46]; the keypoint error there 19.5 -> 2.4 px), object-level moved `table` (+0.20 [+0.01, +0.37]; 17.4 -> 6.2 px); all of them together moved `all` by +0.14 [-0.02, +0.29] and cost `clean` -0.24 [-0.40, -0.06] at 3000 steps. Trained 6000 steps (rollouts 11/20 -> 13/20 clean, 6/20 -> 7-9/20 `all` from step 3000 to 5000), every augmentation lifts `all` by +0.22 [+0.05, +0.38], `table` +0.22 and `lighting` +0.40 [+0.21, +0.55], and its keypoints are 1.6-3.1 px off on every single preset and 6.8 px on `all` (full views: 25.5), yet clean success stays at 31/50 (-0.22) and the single presets at 52-62 %.
    - **Paper 002's views did the opposite of its claim here.** `+masked` keeps `clean` (-0.04 [-0.19, +0.11]) but loses `table` (-0.28 [-0.42, -0.13]); triplets lose `all` (-0.14 [-0.26, -0.04]) and `clean` (-0.24). A masked or cropped sample shows the backbone a frame whose background is already gone, while at run time it always sees the full frame, so the views teach it nothing about ignoring a new table or light (their keypoints on `table` and `lighting` are 24-36 px off, against 17-20 for full views). Paper 002 reports 20 % -> 70-85 %; on this tabletop, at 600 demonstrations and 3000-6000 steps, no lever reaches the issue's targets (`all` >= 70 %).
    - **How precise perception must be** (table 1c): the oracle's decoder keeps 46-50/50 with its positions up to 2 cm off and falls to 17/50 at 3 cm; the focus policies' 3-D target estimates are 4-8 cm off on `all`, with a third of their calls 2 cm or more off even on `clean`. What tracks success in every focus cell is the share of policy calls whose target estimate is within 2 cm (6000 steps: 0.66 and 0.35 of the calls on `clean` and `all`, success 0.62 and 0.36; keypoints only: 0.46 and 0.24, success 0.46 and 0.28), not the median, though failed episodes run longer and weigh more in that share. Split by sub-task (table 1b, 6000 steps), the grasp's estimate is 1.1 cm off at the median on `clean` but 2 cm or more off in 37 % of the grasp calls (`all`: 3.5 cm, 67 %).
    - **Levers on the 3-D estimate did not pay.** `reads positions/keypoints` (the decoder reads the estimated positions only, made from the keypoints and visibility alone): `all` +0.00 [-0.17, +0.17], `clean` -0.14 [-0.32, +0.05] (its `clean` estimate 2.4 cm off against the slot head's 1.2). `position_weight 5.0` brings `all`'s 3-D error from 7.7 to 4.3 cm at 3000 steps, as far as 6000 steps at weight 1 do, but success moves by +0.04 [-0.14, +0.21] on `all` and `clean` alike.
    - **Where the tail comes from: the shape, not the colour** (`scripts/diagnose_failures.py` on the 6000-step cell, every policy call kept in its localisation.jsonl). The episodes are lost at their first call and never recovered: on `clean` the failed episodes' first grasp estimate is 7.6 cm off at the median (successful ones: 1.1 cm), 37 % of them nearer another object than the target, the top camera's keypoint 14.6 px away (1.5), their last grasp call still 9.6 cm off; `all` and `camera` alike (9.1 and 8.2 cm first, 47 % and 38 % on another object). The failed layouts hold 0.42 distractors of the target's colour on average against 0.13 for the successful ones (`all` 0.28 / 0.17, `camera` 0.33 / 0.15), while same-shape distractors do not separate them (0.47 / 0.71): the policy finds the named colour and confuses the shape (a cube, cylinder or sphere of one colour is ~8 px wide in the 96x128 top camera).
    - **Three levers aimed at the shape did not move it** (against every augmentation's 30/30/22/23/24/14 at 3000 steps): `object_embedding 0.5` 28/22/22/23/24/17 (`clean` -0.04 [-0.22, +0.15], `all` +0.06 [-0.12, +0.23]; its failures still on the same-colour layouts, 0.36 against 0.14, first estimate 10.6 cm off, 59 % on another object: a loss on the slot's features does not make the heat map pick the other shape); `text dora` 25/24/23/21/23/10 (`clean` -0.10 [-0.28, +0.09], `all` -0.08 [-0.24, +0.09]); `image 120x160` (objects ~10 px instead of ~8) 23/22/18/22/18/12 (`clean` -0.14 [-0.32, +0.05]). In all three the failed layouts still hold about three times the same-colour distractors of the successful ones (0.36-0.37 against 0.09-0.12 on `clean`).
    - **`lookalikes` is a negative result.** `background` and `distractors` remove or recolour the same-colour look-alikes from the samples they touch, so the training can be passed by colour alone; `lookalikes` puts them back. It narrows the gap (failed layouts 0.29 same-colour distractors against 0.18) but learns slower: 22/23/18/22/17/9 at 3000 steps (`clean` -0.16 [-0.34, +0.03], `all` -0.10 [-0.26, +0.07]; rollouts 3/20 -> 5/20 clean at steps 1000-2000 against 9-11/20 for the other cells), and at 6000 steps 25/28/22/28/22/13 against every augmentation's 31/30/28/31/26/18 at the same budget (`clean` -0.12 [-0.30, +0.07], `all` -0.10 [-0.27, +0.08]).
    - **Why: no backbone trained on demonstrations alone reads the shape word** (`scripts/diagnose_referral.py EXPORT --layouts 200 --presets clean all`, benchmarks/results/referral/*.json). At the first call of 200 evaluation layouts, the instruction names the target and then each other movable object in turn, and the top camera's target map is checked against the object named. The 6000-step every-augmentation policy finds its target in 0.86 of the layouts, another object it is told to find in 0.74 when that object's colour differs, and in 0.33 when only the shape does (`all`: 0.77 / 0.76 / 0.33); lookalikes 6000: 0.74 / 0.58 / 0.28; object embedding 0.85 / 0.78 / 0.29; DoRA 0.76 / 0.74 / 0.24. A demonstration shows one target per layout, and its colour plus the gripper's approach pass the training.
    - **Referrals teach it, closed loop they do not pay yet.** `referral 0.5` makes the backbone follow the instruction: 0.93 / 0.96 / 0.74 on `clean` and 0.87 / 0.91 / 0.69 on `all` after 3000 steps (0.90 / 0.91 / 0.62 already at step 1000), but 26/24/22/24/20/13 of 50 (`clean` -0.08 [-0.26, +0.11], `all` -0.02 [-0.19, +0.15] against every augmentation; rollouts 2/20 -> 11/20 clean at steps 1000-2000, step time 1.3x), its failures still starting wrong (first grasp estimate 11.3 cm off, 58 % nearer another object, on layouts with 0.42 same-colour distractors against 0.08). The keypoint the position head reads (the soft-argmax of the whole map) lies on the object named in only 0.64 / 0.76 / 0.10 of those calls: a map that peaks on the right cube still holds mass on its same-colour neighbour and the average lands between them (in every cell the `same colour` keypoint is on the object in 0.02-0.12 of the calls). Windowing the soft-argmax at inference only (`vision.peak_window=5` in the referral export's config) puts the keypoints where the peaks are (0.92 / 0.96 / 0.74) but moves nothing closed loop (27/50 `clean`, 13/50 `all`): the position head was trained on the blended keypoints. Trained with the window as well (`window 5`), the keypoints follow the peaks (0.91 / 0.96 / 0.66 on `clean`, 0.86 / 0.92 / 0.67 on `all`) and the failures stop being about the shape: 28/31/25/21/22/16 of 50 (`clean` -0.04 [-0.22, +0.15], `all` +0.04 [-0.14, +0.21]; rollouts 6/20 -> 10/20 clean and 3/20 -> 7/20 `all` at steps 1000-2000, the fastest start of any cell with referrals), its failed episodes' first grasp estimate 5.3 cm off and 18 % nearer another object (referrals alone: 11.3 cm, 58 %), on layouts with 0.27 same-colour distractors against 0.21 for its successes (the gap was 0.42 / 0.08). What is left is lost later: the failures' last grasp estimate is 13.1 cm off.

    - **The second data scale pays most** (`+experiment=recipe`: 2000 demonstrations, every augmentation, 14000 steps, EMA export, evaluated with ensemble execution unlike the rows above; 2026-12-22): 41/41/40/35/33/24 of 50, against every augmentation on 600 demonstrations at 6000 steps `clean` +0.20 [+0.02, +0.36], `distractors` +0.22 [+0.04, +0.38], `table` +0.24 [+0.06, +0.40], `lighting` +0.08 [-0.10, +0.26], `camera` +0.14 [-0.05, +0.32], `all` +0.12 [-0.07, +0.30]; against table 0's full-view recipe (2000 demonstrations, 8000 steps: 48/33/20/16/26/4) `all` +0.40 [+0.23, +0.54], `table` +0.40, `lighting` +0.38, at `clean` -0.14 [-0.27, -0.01]. Rollouts (EMA weights, 20 episodes) 11 -> 13 -> 15 -> 15 -> 16 -> 16 /20 clean and 7 -> 9 -> 9 -> 11 -> 12 -> 11 /20 `all` at steps 2000-12000. Training took ~2 h of its 128 min (2 threads, beside other work early on): the issue's 90 minutes and its targets (clean >= 95 %, single presets >= 85 %, `all` >= 70 %) are not met.

    - **Referrals + windowed keypoints at the second scale fix the look-alikes in the image, not yet closed loop** (`+experiment=recipe_referral_window`: the recipe with `referral 0.5` and `window 5`, 8000 steps; 2026-12-22, 2 threads, 59.3 min of training steps at 72 samples/s, 105 min for the whole command with its 2000-episode collect): 38/37/35/31/26/26 of 50. Against the 14000-step recipe (41/41/40/35/33/24, ~95 min of steps) `clean` -0.06 [-0.22, +0.10], `camera` -0.14 [-0.32, +0.05], `all` +0.04 [-0.15, +0.23]: level within the intervals at 60 % of its training time; against table 0's full-view recipe `all` +0.44 [+0.27, +0.58], `table` and `lighting` +0.30, `clean` -0.20 [-0.34, -0.06]. Rollouts (20 episodes) 12 -> 15 -> 16 /20 clean and 9 -> 10 -> 11 /20 `all` at steps 2000 / 4000 / 6000 (the recipe: 11 -> 13 -> 15 and 7 -> 9 -> 9). The referral diagnostic (200 layouts) shows what the levers did: told to find the target's same-colour look-alike, the top camera's map peaks on it in 0.81 of the layouts on `clean` and 0.72 on `all` and the keypoint the position head reads is there too (the 14000-step recipe: peak 0.31 / 0.43, keypoint 0.03 / 0.07); target 0.92 / 0.89, other colours 0.97 / 0.93; the wrist camera lags on the look-alike (0.59 clean). Yet the failed episodes still sit on the same-colour layouts (0.47-0.54 same-colour distractors on `clean`, `distractors`, `table`, `lighting` against 0.10-0.16 for the successes; `camera` and `all` 0.29-0.33 against 0.15-0.19), though their first call now starts right in the image (top keypoint 0.4-0.7 px off, as the successes' 0.3-0.5) and mostly right in 3-D (3.3-6.6 cm off, 12-27 % nearer another object; at 600 demonstrations without the levers 7.6-9.1 cm and 37-47 %): they are lost later, their last grasp estimate 12-15 cm off (successes 0.7-1.7).

    - **The window hurts the wrist camera** (table 1b): in this cell the wrist camera's target keypoint is 13.7-16.5 px from the mask centroid at the median on every preset, `clean` included, 70-73 % of the calls 8 px or more off, where the cells without the window have 0.9-3.0 px on `clean` (every augmentation at 6000 steps: 0.9-2.3 px on the single presets, 3.1 on `all`). The wrist camera sees the target large, and a 5-cell (20-pixel) window around the peak cuts it: the keypoint follows the peak, not the object. The top camera's is 0.7-1.1 px.

    - **The window on the top camera only fixes the wrist keypoint, not success** (`window top 5`: `policy.vision.peak_window=[5,0]`, one per camera; `+experiment=shift_all_referral_window_top fit.rollout_every=0`, 600 demonstrations, 3000 steps, 2 threads, 17.7 min of steps at 90 samples/s; 2026-12-22): the wrist camera's target keypoint is 1.5-3.2 px off again (12.7 px with the window on both) and the top camera's stays at 0.7-1.2, but 26/23/26/24/18/20 of 50 against the window on both cameras' 28/31/25/21/22/16 (`clean` -0.04 [-0.23, +0.15], `all` +0.08 [-0.11, +0.26]) and referrals alone's 26/24/22/24/20/13 (`all` +0.14 [-0.04, +0.31]). Its 3-D target estimate is 1.8 cm off at the median on `clean` with 48 % of the calls 2 cm or more off (`all` 3.8 cm, 67 %), where table 1c's oracle needs under 2 cm: at this scale what is left is the position head's precision, not where the maps look.

    - **At the second scale the top-only window is the best row on every shift preset, within the intervals** (`+experiment=recipe_referral_window_top`: `referral 0.5`, `window top 5`, 2000 demonstrations, 8000 steps; 2026-12-22, 2 threads, AMD EPYC, beside 1-thread π runs for its first ~35 min: 68.8 min of training steps at 62 samples/s, 128 min for the whole command with its 2000-episode collect): 38/38/37/36/30/28 of 50 against the window on both cameras' 38/37/35/31/26/26 (`lighting` +0.10 [-0.08, +0.27], `camera` +0.08 [-0.11, +0.26], `all` +0.04 [-0.15, +0.23]) and the 14000-step recipe's 41/41/40/35/33/24 (`clean` -0.06 [-0.22, +0.10], `all` +0.08 [-0.11, +0.26]); against table 0's full-view recipe `all` +0.48 [+0.31, +0.62], `lighting` +0.40 [+0.21, +0.55], `table` +0.34 [+0.15, +0.50], `clean` -0.20 [-0.34, -0.06]. The wrist camera's target keypoint is 0.9-2.2 px off at the median (13.7-16.5 with the window on both) and the 3-D target estimate 0.5-2.0 cm (0.5-2.8), 45-50 % of the calls 2 cm or more off on `camera` and `all` (24-26 % on the others). Rollouts (20 episodes) 12 -> 13 -> 13 /20 clean and 12 -> 11 -> 12 /20 `all` at steps 2000 / 4000 / 6000. Issue 25's targets (each single preset >= 85 %, `all` >= 70 %) are not met: the camera shift is where the estimate leaves the oracle's 2 cm.

    - **Swapping the wrist camera's position-head input in training lifts every single preset** (`swap wrist 0.3`: `policy.vision.position_swap=[0.0,0.3]`, in 30 % of the training samples the wrist camera's input to the 3-D position head comes from another sample of the batch, the target staying the truth; the tokens the decoder reads are never swapped, and nothing is at run time; `+experiment=recipe_referral_window_top_swap`, 2000 demonstrations, 8000 steps; 2026-12-22, 2 threads alone, AMD EPYC: 48.5 min of training steps at 88 samples/s, 65.5 min for the whole command on the collected data). Why: in the top-only window's evaluation, 6 of its 12 `clean` failures (7 of 14 on `lighting`, 10 of 22 on `all`) had the top camera's target keypoint under 4 px off at the median and the wrist camera's over 4 px, on another thing in its view, and a 3-D estimate 2 cm or more off: the head trusted the wrist. With the swap: 43/41/39/39/32/28 of 50 against 38/38/37/36/30/28 (`clean` +0.10 [-0.06, +0.25], `distractors` +0.06 [-0.10, +0.22], `lighting` +0.06 [-0.11, +0.22], `all` +0.00 [-0.19, +0.19]), against the 14000-step recipe's 41/41/40/35/33/24 at ~50 % of its training time (`lighting` +0.08 [-0.09, +0.25], `all` +0.08 [-0.11, +0.26]), against table 0's full-view recipe `all` +0.48 [+0.31, +0.62], `lighting` +0.46 [+0.27, +0.61], `table` +0.38 [+0.19, +0.53], `clean` -0.10 [-0.23, +0.02]. The lever does what it was for: on the policy calls where the top keypoint is under 4 px off and the wrist keypoint 8 px or more, the 3-D target estimate is 1.8 cm off at the median on `clean` (4.4 without the swap; 42 % of those calls 2 cm or more off against 81 %) and 1.5 on `lighting` (4.7; 37 % against 76 %), and the failures of that kind fall from 6 to 2 on `clean`, 6 to 3 on `distractors`, 5 to 3 on `table`, 7 to 3 on `lighting`; it costs a little where both cameras are right (0.61 cm against 0.51 on `clean`, 1.83 against 1.46 on `camera`). Under the camera shift it helps little (wrong-wrist calls 4.5 cm against 5.4): there the top camera's own mapping has moved, and the `camera` / `all` failures are now mostly estimates off with both keypoints right (9 of 18 and 7 of 22). Rollouts (20 episodes) 10 -> 16 -> 16 /20 clean and 7 -> 9 -> 11 /20 `all` at steps 2000 / 4000 / 6000. Issue 25's targets (clean >= 95 %, each single preset >= 85 %, `all` >= 70 %) are still not met.

    - **At 600 demonstrations the swap lifts the presets near the training look and costs the camera shift** (`+experiment=shift_all_referral_window_top_swap`, 3000 steps; 2026-12-22, 1 thread beside another 1-thread run, AMD EPYC: 26.4 min of training steps at 61 samples/s): 35/33/26/28/16/15 of 50 against the top-only window's 26/23/26/24/18/20 (`clean` +0.18 [-0.01, +0.35], `distractors` +0.20 [+0.01, +0.37], `lighting` +0.08 [-0.11, +0.26], `camera` -0.04 [-0.22, +0.14], `all` -0.10 [-0.28, +0.09]). The 3-D target estimate: 1.4 cm at the median on `clean` (1.8 without the swap; 41 % of the calls 2 cm or more off against 48 %), 1.7 on `lighting` (2.2), but 4.6 on `camera` (4.3) and 4.5 on `all` (3.8): at this scale, with the top camera moved, the wrist view was the better half of the estimate, and the head learnt to lean on the top camera. Rollouts (20 episodes) 4 -> 9 /20 clean and 2 -> 6 /20 `all` at steps 1000 / 2000. Not the main job's lever on its own (its target is `clean` >= 80 % and `all` >= 50 %).

    - **The gripper slot with the swap does not fix the camera shift at 600 demonstrations** (`robot` true: `+experiment=shift_all_referral_window_top_swap_robot`, 3000 steps; 2026-12-22, 1 thread beside another 1-thread run, AMD EPYC: 26.4 min of training steps at 61 samples/s): 24/26/20/22/20/13 of 50 against the swap alone's 35/33/26/28/16/15 (`clean` -0.22 [-0.39, -0.03], `camera` +0.08 [-0.11, +0.26], `all` -0.04 [-0.21, +0.13]); its 3-D target estimate 2.7 cm at the median on `clean` (1.4), 4.5 on `camera` (4.6): the slot costs precision everywhere and buys none under the moved camera at this budget, as it did without referrals, windows or swap (23/23/17/21/19/11). Rollouts 1 -> 5 /20 clean, 0 -> 5 /20 `all` at steps 1000 / 2000.

    - **Without the augmentation the swap moves nothing** (`+experiment=shift_full_swap fit.rollout_every=0`: the main job's full views, no augmentation, `swap wrist 0.3`, 600 demonstrations, 3000 steps; 2026-12-22, 2 threads alone, AMD EPYC: 11.6 min of training steps at 138 samples/s, 16.0 min for the command on the collected data): 43/27/17/11/22/2 of 50 against the main job's 42/33/17/11/27/7 (`clean` +0.02 [-0.12, +0.16], `camera` -0.10 [-0.28, +0.09], `all` -0.10 [-0.23, +0.02]); its 3-D target estimate 0.7 cm on `clean` (0.5), 8.4-9.7 on `table` / `lighting` (7.7-9.1), 18.8 on `all` (15.1). A policy that never saw another look loses both cameras' keypoints under shift, and there is no right camera to fall back on: the main job's default stays without the swap.

    - **Classical domain randomisation in collect is the weaker lever** (the comparison row paper 002 argues against: `collect` randomised, `+experiment=shift_randomised`, full views, no per-sample augmentation, 600 demonstrations, 3000 steps; 2026-12-23, 2 threads alone on a slower AMD EPYC than the other rows': 30.6 min of training steps at 52 samples/s, 62.2 min for the command with its 600-episode collect beside another collect): 28/22/24/15/19/6 of 50 against the full-view baseline's 42/33/17/11/27/7 (`clean` -0.28 [-0.44, -0.10], `distractors` -0.22 [-0.39, -0.03], `table` +0.14 [-0.05, +0.32], `lighting` +0.08 [-0.09, +0.25], `camera` -0.16 [-0.34, +0.03], `all` -0.02 [-0.16, +0.12]) and every per-sample augmentation's 30/30/22/23/24/14 on clean demonstrations (`clean` -0.04 [-0.22, +0.15], `lighting` -0.16 [-0.33, +0.03], `all` -0.16 [-0.31, -0.00]). Its keypoints hold under the table it never saw in that colour (top camera 3.2 px off at the median on `table`, the baseline 17.4) but not under the preset's raking, tinted light (6.5 px; the augmentation's photometric ops: 2.4) nor all shifts at once (19.3 px, 3-D 10.9 cm), and the randomised looks cost precision in distribution (3-D target estimate 1.4 cm on `clean`, 40 % of the calls 2 cm or more off, against 0.5 cm and 17 %). Its rendered camera jitter did not place the moved top camera's targets either: on `camera` 2.8 cm (baseline 3.1), 13 of its 31 failures with both cameras' target keypoints under 8 px off and the grasp's 3-D estimate 2 cm or more off (medians over each episode's grasp calls). Rollouts (20 episodes) 7 -> 11 /20 clean and 3 -> 1 /20 `all` at steps 1000 / 2000: still climbing on `clean`, so part of its cost there is the harder fit.

    - **Rendered camera jitter does not place a camera moved further** (`collect` randomised with every per-sample augmentation, referrals, the top-only window and the wrist swap: `+experiment=shift_all_referral_window_top_swap_randomised`, 600 demonstrations, 3000 steps; 2026-12-23, 2 threads alone on the slower AMD EPYC: 53.4 min of training steps at 30 samples/s, 66.3 min for the command on the collected data). Why: the swap cells' `camera` failures are 3-D estimates off with both keypoints right, and the per-sample `geometric` warp moves the keypoints without moving the camera; rendered camera poses (half the preset's range, the targets the true positions) might teach the position head how a re-mounted camera's keypoints map to the table. 28/24/25/23/17/13 of 50 against the same recipe on clean demonstrations (35/33/26/28/16/15): `clean` -0.14 [-0.32, +0.05], `distractors` -0.18 [-0.36, +0.01], `camera` +0.02 [-0.16, +0.20], `all` -0.04 [-0.21, +0.13]; against the randomisation alone (28/22/24/15/19/6) `all` +0.14 [-0.02, +0.29], `lighting` +0.16 [-0.03, +0.33]. The keypoints stay on the target under the moved camera (top 0.8 px, wrist 1.6 px at the median) and the 3-D estimate does not follow: 5.0 cm on `camera` (clean demonstrations: 4.6), 23 of its 33 `camera` failures with both keypoints under 8 px off and the grasp's estimate 2 cm or more off. A head that learnt camera poses within +-1.5 cm and +-0.03 rad maps the preset's up to +-3 cm and +-0.06 rad as if they were inside that range; the randomised looks cost in-distribution precision again (1.9 cm on `clean` against 1.4). Rollouts (20 episodes) 2 -> 7 /20 clean and 1 -> 5 /20 `all` at steps 1000 / 2000 (clean demonstrations: 4 -> 9, 2 -> 6). So neither the 2-D warp nor rendered jitter makes a moved top camera's keypoints say where the target is; what stays geometric under that shift is the wrist camera with the robot state.

    - **Swapping the top camera's input as well costs precision everywhere and does not place the moved camera** (`swap both 0.3`: `policy.vision.position_swap=[0.3,0.3]`, in 30 % of the training samples per camera that camera's position-head input comes from another sample, the target staying the truth; `+experiment=shift_all_referral_window_top_swap_both`, 600 demonstrations, 3000 steps; 2026-12-23, 1 thread beside another 1-thread run on the slower AMD EPYC: 61.4 min of training steps at 26 samples/s, 88.7 min for the command with its collect). Why: with the wrist swap alone the head learnt to lean on the top camera (4.6 cm on `camera`), and what a re-mounted top camera does not change is the wrist camera with the robot state. 26/26/21/24/16/13 of 50 against the wrist swap's 35/33/26/28/16/15: `clean` -0.18 [-0.35, +0.01], `distractors` -0.14 [-0.32, +0.05], `camera` +0.00 [-0.18, +0.18], `all` -0.04 [-0.21, +0.13]. The grasp's 3-D estimate is 3.4 cm off at the median on `clean` (wrist swap 1.4), 69 % of the grasp calls 2 cm or more off, and 4.3 cm on `camera` (4.6): a head that must do without the top camera a third of the time learns the wrist camera's and state's mapping no better than 3-4 cm from 540 demonstrations, and pays for it where the top camera was right. Its failures are still mostly estimates off with both keypoints right (12 of 24 on `clean`, 21 of 34 on `camera`), then a wrong wrist keypoint (9-10 per preset). Rollouts (20 episodes) 2 -> 6 /20 clean and 1 -> 5 /20 `all` at steps 1000 / 2000 (wrist swap: 4 -> 9, 2 -> 6).

    - **The wrist camera's geometry made explicit places the moved camera a little better and costs `clean`** (`ray wrist`: `policy.vision.wrist_ray=wrist`, a second 3-D estimate = a learnt scale x the state's end-effector xyz + a(wrist keypoints) + the gripper's height x g(wrist keypoints), the form a camera fixed to a gripper that keeps its orientation has, no calibration; a learnt gate per slot, from every camera's visibilities, the state and the two estimates' disagreement, mixes it with the position head's; both estimates also learn the positions on their own, the ray from the wrist input before any swap; models.common.focus.WristRayHead; `+experiment=shift_all_referral_window_top_swap_ray`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads alone on the slower AMD EPYC: 71.7 min of training steps at 22 samples/s, 85.4 min for the command on the collected data). 28/27/26/24/20/19 of 50 against the wrist swap's 35/33/26/28/16/15: `clean` -0.14 [-0.32, +0.05], `distractors` -0.12 [-0.30, +0.07], `table` +0.00, `lighting` -0.08 [-0.26, +0.11], `camera` +0.08 [-0.11, +0.26], `all` +0.08 [-0.10, +0.26]; the best `camera` and `all` of the 600/3000 cells, and no interval excludes zero. The grasp's 3-D estimate (the mix): 1.9 cm at the median on `clean` (wrist swap 1.4), 3.5 on `camera` (4.6), 4.3 on `all` (4.5). Where it pays and where it does not (`eval.localisation` now records each estimate and the gate per call): with the gripper 5-15 cm from the target the ray is the better estimate on every preset (`clean` 1.3 cm against the head's 2.6, `camera` 3.6 against 4.3, `all` 3.9 against 4.6) but the gate gives it only 0.23-0.29; within 5 cm both are ~1 cm (the gate 0.3-0.4); beyond 15 cm, the target out of the wrist view, the ray is 11-14 cm off and the gate 0.05-0.07. In training the ray learnt slower than the head (its own loss 1.1 against 0.41 at step 540, equal at 3000: 0.18 against 0.21; on held-out frames 0.35 against 0.16), and its `camera` error at 5-15 cm (3.6 cm, 1.3 on `clean`) is more than a wrist camera re-mounted by 0.06 rad moves it at that height (under 1 cm). Failures: mostly estimates off with both keypoints right (9 of 22 on `clean`, 17 of 30 on `camera`), then a wrong wrist keypoint (7-10 per preset). Rollouts (20 episodes) 5 -> 12 /20 clean and 3 -> 6 /20 `all` at steps 1000 / 2000 (wrist swap: 4 -> 9, 2 -> 6).

    - **Mixing the ray by each estimate's predicted precision trusts it where it is worst** (`ray wrist precision`: `policy.vision.wrist_mix=precision`, the same MLP predicts each estimate's Laplace scale per slot, trained by the likelihood of that estimate's own detached error, the ray's from the wrist input as seen; the ray's weight is its share of the precisions, detached, so the mixed loss never moves it; `+experiment=shift_all_referral_window_top_swap_ray_precision`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads alone on the slower AMD EPYC: 66.0 min of training steps at 27 samples/s, 74.2 min for the command on the collected data). Why: with the gate the ray got a quarter of the weight where it was twice as precise, and the gate learns through a mix that reads the swapped wrist input. 24/24/23/22/16/16 of 50 against the gated ray's 28/27/26/24/20/19: `clean` -0.08 [-0.26, +0.11], `distractors` -0.08 [-0.26, +0.11], `table` -0.06 [-0.25, +0.13], `lighting` -0.04 [-0.23, +0.15], `camera` -0.08 [-0.26, +0.11], `all` -0.06 [-0.24, +0.12]. The precision weights do give the ray more where it is good (0.39-0.41 at 5-15 cm from the target, the gate 0.23-0.29), but also 0.25 beyond 15 cm, where the target is out of the wrist view and the ray is 11-15 cm off (the gate: 0.05-0.07): the grasp's 3-D estimate is 3.2 cm off at the median on `clean` (gated ray 1.9), 5.2 cm beyond 15 cm against the head's own 3.5. The scales are learnt on training frames, where the ray fits its targets (its own loss 0.20 in training at step 3000, 0.35 on held-out frames), so they say what the ray's error was on the frames it memorised, not what it is on a new layout. Failures: 13 of 26 on `clean` and 21 of 34 on `camera` are estimates off with both keypoints right.

    - **A fixed camera's keypoint mapped to the table is the lever the 3-D estimate needed** (`ray wrist + top lift`: `policy.vision.table_lift=top`, a third estimate in the wrist ray's gate, each slot's 3-D position from the top camera's keypoint and visibility of that slot alone, an MLP with the form of a fixed camera's homography to the table and no calibration; the gate's softmax over head / ray / lift; models.common.focus.TableLift; `+experiment=shift_all_referral_window_top_swap_ray_lift`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads on the slower AMD EPYC, a test run beside it for the first 40 min: 63.3 min of training steps at 27.6 samples/s, 72.7 min for the command on the collected data). Why: in the ray cells' grasp calls the top camera's target keypoint was 0.5-0.8 px off (about 0.5 cm on the table) while the position head's estimate was 3.5-3.9 cm off with the gripper more than 15 cm from the target. 41/38/38/37/21/23 of 50 against the gated ray's 28/27/26/24/20/19: `clean` +0.26 [+0.08, +0.42], `distractors` +0.22 [+0.03, +0.39], `table` +0.24 [+0.05, +0.41], `lighting` +0.26 [+0.07, +0.43], `camera` +0.02 [-0.17, +0.21], `all` +0.08 [-0.11, +0.26]; against the wrist swap (35/33/26/28/16/15) `clean` +0.12 [-0.05, +0.28], `all` +0.16 [-0.03, +0.33]. At 600 demonstrations and 3000 steps it matches the 2000-demonstration, 8000-step swap recipe on `clean` and the single appearance presets (43/41/39/39), and the main job's `clean` (40/50). Rollouts (20 episodes) 8 -> 17 /20 clean and 3 -> 8 /20 `all` at steps 1000 / 2000 (gated ray 5 -> 12, 3 -> 6). Where it pays (grasp calls, median cm with the share 2 cm or more off): beyond 15 cm from the target the lift is 1.3 cm off (32 %) on `clean` against the head's 3.9 (79 %) and the ray's 10.5, and the gate gives it 0.71, so the mix is 1.5 cm (the gated ray's mix: 5.2); at 5-15 cm 0.9 cm (ray 0.8, head 1.5, lift 1.6; weights ray 0.34, lift 0.18); within 5 cm the lift is 2.5 cm off (the gripper over the object) and gets 0.01. `distractors`, `table` and `lighting` alike (lift 1.3-1.4 cm beyond 15 cm). It does not place a moved camera: on `camera` the lift is 4.1 cm off beyond 15 cm (89 % of the calls 2 cm or more) and still gets 0.66, the mix 4.6 cm, and 15 of its 29 failures are estimates off with both keypoints right (`all`: 13 of 27; `clean` 3 of 9). Its own loss stays the highest (0.65 in training, 0.58 held out, against the head's 0.19 / 0.17): it is wrong on every carried frame, which the gate learns to ignore.

    - **The lift read against the gripper places the moved camera better and costs every other preset, `table` most** (`ray wrist + top lift from the gripper`: `policy.vision.table_lift_relative=true` with `robot_slot=true`, the lift reading each slot's top keypoint minus the gripper slot's, both visibilities and the state, plus the gripper's position from the state, never the absolute keypoint; `+experiment=shift_all_referral_window_top_swap_ray_lift_relative`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads alone on the slower AMD EPYC: 48.8 min of training steps at 32.8 samples/s, 58.9 min for the command on the collected data). Why: the plain lift's `camera` failures were keypoints right and the 3-D estimate off, and a re-mounted camera moves the target's and the gripper's keypoints alike. 32/33/21/29/28/13 of 50 against the plain lift's 41/38/38/37/21/23: `clean` -0.18 [-0.34, -0.01], `distractors` -0.10 [-0.27, +0.08], `table` -0.34 [-0.50, -0.15], `lighting` -0.16 [-0.33, +0.03], `camera` +0.14 [-0.05, +0.32], `all` -0.20 [-0.37, -0.01]. In training it is the better estimate (its own held-out loss 0.18 at step 2000 against the plain lift's 0.64, since it also knows where a carried object is), and at the grasp calls it is within 5 cm of the target where the plain lift is not (0.9 cm against 2.5, gate 0.78 against 0.01), and 3.6 cm off beyond 15 cm on `camera` (plain 4.1), the mix 2.9 (4.6). But beyond 15 cm on `clean` it is 3.0 cm off against 1.3, and on `table` 7.8 cm, with 15 of the 29 `table` failures keypoints right and the 3-D estimate off (plain lift: 3 of 12): the target's keypoint and the state are what the plain lift read well there, so the third input, the gripper's keypoint under a new table, is what is off, and measured it is: the gripper slot's top keypoint against the gripper's mask centroid (`robot_px`, now in eval.localisation's record; `.venv/bin/python -m train stage=evaluate +experiment=shift_all_referral_window_top_swap_ray_lift_relative "eval.presets=[clean,table,camera,all]" eval.episodes=20 evaluate_dir=/tmp/rel_eval results.dir=/tmp/rel_r`, 130-141 calls per preset) is 2.0 px off at the median on `clean` with none of the calls 8 px or more off, 4.2 px on `table` with 40 % of them, 2.2 px (3 %) on `camera`, 3.6 px (34 %) on `all`. Rollouts (20 episodes) 2 -> 14 /20 clean and 2 -> 7 /20 `all` at steps 1000 / 2000 (plain lift 8 -> 17, 3 -> 8).

    - **Both lifts in one gate learn a switch by distance to the target, not by the shift** (`ray wrist + top lift plain and from the gripper`: `policy.vision.table_lift_both=true`, the plain lift beside the relative one as a fourth estimate of the gate's softmax, each trained on its own, the gate also reading the two lifts' disagreement; models.common.focus.WristRayHead; `+experiment=shift_all_referral_window_top_swap_ray_lift_both`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads on the slower AMD EPYC, short test runs beside it in its first 5 min: 74.5 min of training steps at 23.4 samples/s, 82.3 min for the command on the collected data). Why: the plain lift was right beyond 15 cm under a fixed camera and the relative one within 5 cm and under the moved camera, and their disagreement is what a moved camera or a misread gripper keypoint changes. 34/34/27/34/19/17 of 50 against the plain lift's 41/38/38/37/21/23: `clean` -0.14 [-0.30, +0.03], `distractors` -0.08 [-0.25, +0.10], `table` -0.22 [-0.39, -0.03], `lighting` -0.06 [-0.23, +0.12], `camera` -0.04 [-0.22, +0.15], `all` -0.12 [-0.30, +0.07]; against the relative lift alone (32/33/21/29/28/13) `table` +0.12 [-0.07, +0.30], `camera` -0.18 [-0.36, +0.01]. What the gate learnt (grasp calls, `clean`): within 5 cm of the target the relative lift gets 0.82 (0.9 cm off; the plain 2.3 cm, weight 0.00), beyond 15 cm the plain one 0.57 (1.45 cm; relative 3.1 cm, 0.31), and the ray ~0.02 everywhere (the plain lift's cell: 0.34 at 5-15 cm), so the mix is 0.85 / 1.26 / 1.92 cm within 5 / 5-15 / beyond 15 cm. Under a shift that split stays: on `table` beyond 15 cm the plain lift is 1.24 cm off and the relative one 9.2 cm, yet the gate still gives the relative one 0.55 and the mix is 7.1 cm (plain lift's cell: 1.5 cm on `clean`, the lift 1.3-1.4 cm on `table`), 11 of its 23 `table` failures keypoints right and the 3-D estimate off; on `camera` both lifts are off beyond 15 cm (plain 4.3 cm, relative 6.2) and at 5-15 cm the ray is 1.6 cm off against the relative lift's 4.2 yet gets 0.03, the mix 3.2 cm, 16 of 31 failures keypoints right and the 3-D estimate off. In training the lifts disagree where they always do (the gripper over the target, a carried object), never because a table or a camera changed, so the disagreement teaches the gate distance, not shift; held out at step 3000 the relative lift is the better estimate (0.18 against the plain one's 0.59, the head 0.20, the ray 0.35) and the gate gives it 0.56 on average. Rollouts (20 episodes) 6 -> 14 /20 clean and 1 -> 7 /20 `all` at steps 1000 / 2000 (plain lift 8 -> 17, 3 -> 8).

    - **Jittering the gripper's keypoint in training moves the gate toward the plain lift under a new table, not far enough** (`... with gripper jitter 0.3`: `policy.vision.gripper_jitter=0.3`, in 30 % of the training samples the gripper keypoint that the relative lift reads into the gate's mix moved by up to ~10 px, models.common.focus.jitter_gripper_keypoint; `+experiment=shift_all_referral_window_top_swap_ray_lift_both_jitter`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads alone on the faster AMD EPYC (Zen 5, AVX-512): 12.0 min of training steps at 148 samples/s, 18.1 min for the command with its collect). Why: with both lifts the gate kept the relative lift under a new table, where the gripper's keypoint was off, because in training the lifts never disagreed for that reason. 35/38/26/34/27/20 of 50 against both lifts without the jitter (34/34/27/34/19/17): `clean` +0.02 [-0.16, +0.20], `table` -0.02 [-0.21, +0.17], `camera` +0.16 [-0.03, +0.34], `all` +0.06 [-0.13, +0.24]; against the plain lift (41/38/38/37/21/23) `clean` -0.12 [-0.28, +0.05], `table` **-0.24 [-0.41, -0.05]**, `camera` +0.12 [-0.07, +0.30], `all` -0.06 [-0.24, +0.13]. Its 27/50 on `camera` is the best of any 600-demonstration cell. On `table` beyond 15 cm from the target the gate now gives the plain lift 0.45 and the relative one 0.36 (without the jitter 0.55 to the relative one), and the mix is 3.3 cm off (7.1), the plain lift 1.4 and the relative 8.4; within 5 cm it still gives the relative lift 0.74-0.79 on every preset: it switches by distance, with a softer switch. Held out at step 3000 the relative lift is again the better estimate (0.16 against the plain one's 0.53, the head 0.15, the ray 0.34). Rollouts (20 episodes) 8 -> 16 /20 clean and 2 -> 8 /20 `all` at steps 1000 / 2000. **What it showed: the gripper's keypoint is off because of the keypoint window, not the table alone.** In this cell's grasp calls the gripper slot's top keypoint is 1.4 / 3.4 / 5.2 px from the gripper's mask centroid on `clean` with the gripper within 5 / 5-15 / beyond 15 cm of the target (`table` 2.4 / 5.2 / 10.9, `camera` 1.7 / 2.7 / 5.5; first 20 episodes), while the target's is 0.5-0.9 px: the top camera's 5-cell (20 px) window cuts a raised gripper, which from above is up to ~37 px tall. The same export with the gripper slot's window changed at inference only (`policy.vision.robot_window`, 20 episodes on `clean`, `table`, `camera`; the heat maps are trained on the whole map, the window is read-out only): 13 cells 0.4-0.6 px on `clean`, 0.4-0.5 on `camera`, 0.8 / 1.7 / 3.8 on `table`; the whole map 0.3-0.6 on `clean` but 41 px at 5-15 cm on `table`, where the dark table holds gripper-like mass; 9 cells 0.5 / 0.8 / 2.6 on `clean`. The lifts were trained on the windowed keypoint, so closed loop that says nothing yet: the cell below trains with the window.

    - **The gripper's own window makes the relative lift the best cell on `all` and `camera`** (`window top 5 gripper 13`: `policy.vision.robot_window=13`, the gripper slot's keypoint the soft-argmax of the 13 x 13 heat-map cells around its peak on every camera, the objects' still 5 on the top camera; `+experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads on the faster AMD EPYC (Zen 5), with test runs beside it for ~10 of its minutes: 19.9 min of training steps at 80.6 samples/s, 30.7 min for the command with its collect). Why: the relative lift reads the gripper's keypoint, which the 5-cell window cut (above). 35/36/25/35/33/24 of 50 against the relative lift with the objects' window (32/33/21/29/28/13): `all` **+0.22 [+0.03, +0.39]**, `camera` +0.10 [-0.09, +0.28], `lighting` +0.12 [-0.07, +0.30], `table` +0.08 [-0.11, +0.26], `clean` +0.06 [-0.12, +0.24]; against the plain lift (41/38/38/37/21/23) `camera` **+0.24 [+0.04, +0.41]**, `all` +0.02 [-0.17, +0.21], `clean` -0.12 [-0.28, +0.05], `table` **-0.26 [-0.43, -0.07]**. Its 33/50 on `camera` and 24/50 on `all` are the best of any 600-demonstration cell. The gripper slot's top keypoint in the grasp calls is now 0.4-0.6 px from the gripper's mask centroid on `clean` in every distance bin (the jittered cell: 1.4 / 3.4 / 5.2 px), 0.4-0.6 on `camera`, and on `table` 0.9 / 1.0 / 2.7 px within 5 / 5-15 / beyond 15 cm (2.4 / 5.2 / 10.9). **What is left on `table` is the gripper lost on the dark table, in the failing layouts only**: beyond 15 cm from the target the failed `table` episodes' gripper keypoint is 21.5 px off at the median, 57 % of those calls 8 px or more off, and the lift 18.8 cm off, where the successful episodes' is 1.4 px (none 8 px off) and their lift 1.0 cm; the target's own keypoint is 0.6-0.8 px in both. `all` alike (11.3 px, 52 %; successes 1.1 px). On `clean` the failures are another kind: the gripper keypoint right (0.4-0.6 px), the lift 4.9-6.2 cm off, the failed layouts holding 0.40 same-colour distractors against 0.17 (`scripts/diagnose_failures.py`). Held out at step 3000 the relative lift's loss is 0.18 (the head 0.19, the ray 0.35), the gate gives it 0.57. Rollouts (20 episodes) 4 -> 13 /20 clean and 3 -> 6 /20 `all` at steps 1000 / 2000.

    - **At 2000 demonstrations the plain lift changes little: the gate no longer uses it, and `camera` is what is left** (`ray wrist + top lift`, 2000 demonstrations, 8000 steps, EMA, ensemble: the swap recipe with `policy.vision.wrist_ray=wrist` and `table_lift=top`; `+experiment=recipe_referral_window_top_swap_ray_lift`, 2026-12-24, 2 threads on the faster AMD EPYC (Zen 5), with the fast test tier at `nice 19` beside it for 23 of its minutes and a one-thread training run at `nice 19` for 20: 59.5 min of training steps at 71.7 samples/s, 101.1 min for the command with its collect). Why: the plain lift was the best 600-demonstration cell. 42/43/40/41/28/26 of 50 against the swap recipe's 43/41/39/39/32/28: `clean` -0.02 [-0.16, +0.12], `distractors` +0.04 [-0.11, +0.19], `table` +0.02 [-0.14, +0.18], `lighting` +0.04 [-0.12, +0.20], `camera` -0.08 [-0.26, +0.11], `all` -0.04 [-0.23, +0.15]; against the plain lift at 600 demonstrations (41/38/38/37/21/23) `camera` +0.14 [-0.05, +0.32], `all` +0.06 [-0.13, +0.25]. `distractors` 43/50 = 0.86 is the first single preset at the issue's 85 %; `table` 0.80 and `lighting` 0.82 are near it, `camera` 0.56 is not. Held out at step 8000 the position head is 0.13 and the lift 0.57 (at 600 demonstrations: 0.59 against the head's 0.20), and the gate gives the lift 0.08 on average (grasp calls: 0.01 within 5 cm of the target, 0.30-0.34 beyond 15 cm, where it is 1.3-1.4 cm off on `clean` and `table` like the head's 1.8-2.3): with more data the head learnt what the lift knew. The `camera` failures (22) are keypoints right and the 3-D estimate off (first grasp estimate 5.3 cm off, top keypoint 0.3 px), and there the gate under-trusts the wrist ray, which a moved top camera does not move: at 5-15 cm from the target the ray is 1.4 cm off, the head 3.2, the gate gives the ray 0.27, and the mix is 2.7 cm off; within 5 cm 0.7 against the head's 1.9, weight 0.20, the mix 1.8 (`clean`: the mix equals the ray, 0.4-0.5 cm). Rollouts (20 episodes) 17 / 17 / 17 /20 clean and 9 / 9 / 10 /20 `all` at steps 2000 / 4000 / 6000 (the swap recipe 16 / 16 /20 and 9 / 11 /20 at steps 4000 / 6000).

    - **The table in the robot's own colour finds the gripper on a new table: the best `all` and `camera` of any cell at 600 demonstrations** (`augment object+robot table+photo+geo`: `fit.data.augment.robot_table=0.5` on the relative lift with the gripper's window; `+experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table`, 600 demonstrations, 3000 steps; 2026-12-24, 2 threads alone on the faster AMD EPYC (Zen 5): 20.3 min of training steps at 79.0 samples/s, 24.4 min for the command on the collected data). Why: the gripper-window cell's `table` failures had the gripper's keypoint 21.5 px off beyond 15 cm, the target's right. 37/35/36/35/39/27 of 50 against the gripper-window cell (35/36/25/35/33/24): `table` **+0.22 [+0.03, +0.39]**, `camera` +0.12 [-0.06, +0.29], `all` +0.06 [-0.13, +0.25], `clean` +0.04 [-0.13, +0.21]; against the plain lift (41/38/38/37/21/23) `camera` **+0.36 [+0.17, +0.52]**, `all` +0.08 [-0.11, +0.26], `clean` -0.08 [-0.24, +0.08], `table` -0.04 [-0.21, +0.13]. On `table`'s grasp calls beyond 15 cm from the target the gripper's keypoint is now 1.4 px off at the median (2.7) and the mix 1.6 cm (11.7); at 5-15 cm 1.0 px and 1.3 cm (2.2). Its 39/50 on `camera` beats the 2000-demonstration recipes (28-32). Rollouts (20 episodes) 11 -> 16 /20 clean and 5 -> 11 /20 `all` at steps 1000 / 2000, the best at step 2000 of any 600-demonstration cell.

    - **At 2000 demonstrations the robot-coloured table with the relative lift puts `table` at the issue's 85 % and every other single preset one episode short of it; `all` 0.68** (`augment object+robot table+photo+geo`, `wrist + top lift from the gripper`, `top 5 gripper 13`: the swap recipe with the gated wrist ray, the top lift read against the gripper, the gripper's 13-cell window and `fit.data.augment.robot_table=0.5`; `+experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table`, 2000 demonstrations, 8000 steps, EMA, ensemble; 2026-12-25, 2 threads on the faster AMD EPYC (Zen 5), the fast test tier at `nice 19` beside it for 35 of its minutes: 50.7 min of training steps at 84.1 samples/s, 69.7 min for the command on the collected data). Why: the same levers were the best cell at 600 demonstrations (37/35/36/35/39/27), and at this scale the plain lift had been left unused by the gate (above). 41/42/44/42/42/34 of 50 against the swap recipe's 43/41/39/39/32/28: `camera` **+0.20 [+0.03, +0.36]**, `all` +0.12 [-0.07, +0.30], `table` +0.10 [-0.05, +0.25], `lighting` +0.06 [-0.10, +0.21], `clean` -0.04 [-0.19, +0.11]; against the plain lift's recipe (42/43/40/41/28/26) `camera` **+0.28 [+0.10, +0.44]**, `all` +0.16 [-0.03, +0.34]; against the same levers at 600 demonstrations `table` +0.16 [+0.00, +0.31], `all` +0.14 [-0.05, +0.32]; against table 0's full-view recipe (48/33/20/16/26/4) `all` **+0.60 [+0.42, +0.72]**, `lighting` +0.52 [+0.33, +0.66], `table` +0.48 [+0.30, +0.62], `camera` +0.32 [+0.14, +0.48], `clean` -0.14 [-0.27, -0.01]. Unlike the plain lift, the relative one stays in use at this scale (gate weight 0.63-0.72 beyond 15 cm from the target, 0.36-0.53 nearer), and under the moved camera the mix is 1.5 cm off beyond 15 cm and 0.8 cm at 5-15 cm (the plain lift's recipe: first grasp estimates of its `camera` failures 5.3 cm off, the mix 2.7 cm at 5-15 cm). What is left is finding the named object: the 9 `clean` failures sit on layouts with 0.56 same-colour distractors against the successes' 0.17, their first estimate on another object in 0.33 of them; the 6-8 failures each on `table`, `lighting` and `camera` start with the top camera's target keypoint 17-25 px off at the median, on another object in half of them (successes 0.3-0.4 px). Re-evaluated on `clean` and `all` with the estimate's distance to the gripper recorded (`ee_offset_cm`; the same export and layouts, 41/50 and 34/50 again): every grasp call made after the gripper closed away from the target (over 5 cm) is at the gripper (56 calls on `clean`, 178 on `all`; successes 0-1): a missed grasp is not recovered; before the first close the failed episodes' estimates are 2.2 / 6.5 cm off at the median (52 % / 80 % over 2 cm; successes 0.5 / 1.0 cm, 3 % / 17 %). Rollouts (20 episodes) 12 -> 17 -> 17 /20 clean and 12 -> 14 -> 17 /20 `all` at steps 2000 / 4000 / 6000, the best `all` of any run. Against issue 25's strong-recipe targets: `table` 0.88 meets 85 %; `distractors`, `lighting`, `camera` 0.84 and `all` 0.68 are each one episode short; `clean` 0.82 is not near 95 %; its 50.7 min of training steps are within the 90 minutes (collecting and segmenting the 2000 demonstrations takes another ~19 min on this CPU).

    - **Another sample's gripper in the relative lift stops the estimate sitting at the gripper, not the failures** (`... with gripper swap 0.5`: `policy.vision.gripper_swap=0.5`, in half of the as-rendered training samples, those without a geometric warp, the relative lift reads another as-rendered sample's gripper keypoint, visibility and state beside its own target's keypoint, the truth staying its own target; models.common.focus.gripper_swap_rows; `+experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap`, 600 demonstrations, 3000 steps; 2026-12-25, 2 threads on the faster AMD EPYC (Zen 5), alone: 17.9 min of training steps at 89.2 samples/s, 22.3 min for the command on the collected data). Why: in the robot-table cell's failed episodes 24-42 % of the approach's grasp calls (gripper over 5 cm from the target) had a 3-D estimate off by about the gripper's own distance from the target (successes 0-2 %; the plain lift at 2000 demonstrations alike): the estimate sat at the gripper, and a demonstration's gripper descends only onto its object, so a lift reading the state might have learnt "gripper low: the object is here". 41/41/38/36/38/29 of 50 against the robot-table cell's 37/35/36/35/39/27: `clean` +0.08 [-0.08, +0.24], `distractors` +0.12 [-0.05, +0.28], `all` +0.04 [-0.15, +0.23], `camera` -0.02 [-0.18, +0.14]; against the plain lift (41/38/38/37/21/23) `camera` **+0.34 [+0.15, +0.50]**, `all` +0.12 [-0.07, +0.30]. Its 41/50 `clean` ties the best at 600 demonstrations and its 29/50 `all` is the best, within the intervals. The evaluation now records each estimate's distance to the gripper (`ee_offset_cm`; `scripts/diagnose_failures.py`'s `at gripper`: the approach's calls whose estimate is nearer the gripper than its target). Re-evaluated with it (same export, same 50 layouts, 37/50 and 27/50 again), the robot-table cell's failed episodes have 0.39 (`clean`) and 0.58 (`all`) of their approach calls at the gripper (successes 0.00-0.02), the estimate 2.5-2.9 cm from it, the relative lift carrying it (gate 0.87), and the target's own top keypoint 31-38 px off, where the gripper is. **Those calls all come after the gripper has closed away from the target** (the commanded gripper 0.95-0.99 closed there, 0.01 in the successes' approach; the gripper at 6-9 cm height against their 13): a missed grasp, after which the target's heat map takes the closed, empty gripper for the held object, as in every `place` frame, and the policy never reopens. Every such call (gripper closed, over 5 cm from the target) of every failed episode is at the gripper, in both cells and at 2000 demonstrations. The miss comes first: before the gripper first closes, the failed episodes' grasp estimates are 2.2 / 3.3 cm off at the median on `clean` / `all` (59 % / 77 % over 2 cm; successes 0.8 / 1.6 cm, 6 % / 27 %). With the swap the at-gripper share is 0.41 / 0.51 (0.45-0.60 on the other presets), those estimates 9-12 cm from the gripper with the lift's gate at 0.25-0.39, and the same picture before the close (1.9 / 3.8 cm, 50 % / 80 % over 2 cm; successes 0.6 / 1.2): the swap changed what the lift reads after a miss, not the miss. Rollouts (20 episodes) 9 -> 16 /20 clean and 6 -> 13 /20 `all` at steps 1000 / 2000 (robot-table cell 11 -> 16 and 5 -> 11).
    - **The main job now trains with these levers and meets its targets** (since 2026-12-25: `configs/object_centric/act.yaml`, this gripper-swap cell's settings, chosen by the policy's name; executed with temporal ensembling, the default since table 2; `object_centric=none` is the earlier full-view job, which every cell of this table pins). A fresh clone's `bash scripts/setup.sh` on the faster AMD EPYC (Zen 5): 40/50 = 0.80 `clean` and 30/50 = 0.60 `all`, against the full-view job's 40/50 and 3/50 (`all` **+0.54 [+0.37, +0.67]**); on the single presets (the same export, evaluation only) 40/38/37/38 of 50 against the full-view export's 33/17/11/27 (align), `lighting` **+0.52 [+0.33, +0.66]**, `table` **+0.42 [+0.23, +0.57]**, `camera` **+0.22 [+0.03, +0.39]**, `distractors` +0.14 [-0.03, +0.30]; 21.2 min end to end, alone, 13.6 of them training steps at 117.7 samples/s. The gripper-swap cell's own export executed with ensembling reads 42/50 and 29/50 (align: 41 and 29). On the same data the same recipe trained 2500 steps read 43/50 and 28/50, 2000 steps 34/50 and 23/50 (`clean` -0.12 [-0.28, +0.05] against 3000; one thread each, two runs side by side): at 2000 it has not converged, and 3000 stays.
    - **Recorded misses teach the policy to reopen and grasp again; they do not yet raise its success** (`recorded misses 0.3`: `collect.retry=0.3`: in 30 % of the demonstrations the expert closes its first grasp 4-5.5 cm beside the object on purpose, then reopens, rises and grasps it, and no training chunk holds a frame of the miss itself (`expert.miss`), so the miss is never a label and the recovery is (data/sim/expert.py; DART-style, the states an expert's disturbed execution reaches labelled with its corrections); on the gripper-swap cell's levers; `+experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_retry`, 600 demonstrations (41,593 frames), 3000 steps; 2026-12-25, 2 threads on the faster AMD EPYC (Zen 5), with tests at `nice 19` and a niced collect beside it: 22.0 min of training steps at 72.7 samples/s, 33.8 min for the command with its collect). Why: in the gripper-swap cell's failed episodes every grasp call after the gripper had closed away from the target has the estimate at the gripper, and the policy never reopens; no demonstration had ever shown a closed, empty gripper beside its object. 38/38/40/36/38/33 of 50 against the gripper-swap cell's 41/41/38/36/38/29: `clean` -0.06 [-0.22, +0.10], `distractors` -0.06 [-0.22, +0.10], `table` +0.04 [-0.12, +0.20], `lighting` and `camera` +0.00 [-0.17, +0.17], `all` +0.08 [-0.11, +0.26]; its 33/50 `all` is the best of any 600-demonstration cell, within the intervals. What changed is the behaviour after a miss (evaluation's new `regrasps`: episodes with more gripper closes than the plan has grasps; both exports re-evaluated on `clean` and `all`, the same layouts, the same successes): the gripper-swap cell closes its gripper exactly once in each of its 100 episodes; this cell re-grasps in 11 of 50 `clean` episodes, 6 of them successes, and 14 of 50 `all`, 5 successes. The first try is where it loses: successes with a single close 32/50 on `clean` against 41 (-0.18 [-0.34, -0.01]; `all` 28 against 29), and 3 `clean` failures close 4-7 times without ever getting hold. Rollouts (20 episodes) 9 -> 15 /20 clean and 7 -> 14 /20 `all` at steps 1000 / 2000 (gripper swap 9 -> 16 and 6 -> 13).
    - **At 2000 demonstrations recorded misses change neither the success nor, mostly, the failures** (`recorded misses 0.3` on the robot-table recipe: 2000 demonstrations, 8000 steps, EMA, ensemble; `+experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_retry`; 2026-12-25, 2 threads on the faster AMD EPYC (Zen 5), the full test suite at `nice 19` beside it for its first 60 minutes: 57.3 min of training steps at 74.4 samples/s, 83.7 min for the command on the collected data; the collect took another 42 min at `nice 10` beside the 600-demonstration cell). 43/42/43/42/41/31 of 50 against the recipe's 41/42/44/42/42/34: `clean` +0.04 [-0.11, +0.19], `distractors` and `lighting` +0.00 [-0.15, +0.15], `table` -0.02 [-0.16, +0.12], `camera` -0.02 [-0.17, +0.13], `all` -0.06 [-0.24, +0.12]. Its `clean` 0.86 and every single preset at 0.82-0.86 are the recipe's level again, `all` 0.62; the issue's targets (clean >= 95 %, single presets >= 85 %, `all` >= 70 %) are not met. Unlike at 600 demonstrations it rarely tries again: re-grasps in 1 `clean` and 5 `all` episodes, none successful, and 0-1 on the other presets; the other failures close once and hold. Executed with align instead of ensembling (evaluation only, same export and layouts) it re-grasps more, 5 `clean` (2 successes) and 8 `all` (none), at 42/50 and 34/50: the ensemble's average of older chunks keeps the gripper command closed for part of a reopen, but with either execution the recovery seldom ends in a grasp at this scale. Rollouts (20 episodes, EMA weights) 17 -> 16 -> 16 /20 clean and 15 -> 12 -> 15 /20 `all` at steps 2000 / 4000 / 6000 (the recipe 12 -> 17 -> 17 and 12 -> 14 -> 17).

    - **Every `clean` failure of the best cells is a look-alike's: the policy finds the named colour, not the shape** (`scripts/diagnose_failures.py`, which now gives each failed episode's cause and the successes per layout kind; evaluation only, the cells' own evaluation logs). On the robot-table recipe (2000 demonstrations, 41/50 `clean`), the 35 `clean` layouts without a same-colour object or receptacle beside the named ones give 34 successes, the 11 with a same-colour object of another shape 7, and the 4 with a same-colour receptacle of another shape none; its 9 failures are 3 grasps of the same-colour object, 3 places on the same-colour receptacle, 1 missed grasp, 1 drop, 1 never placed. `distractors` 35/35, 7/11, 0/4; `all` 28/35, 5/11, 1/4 (its failures 7 wrong object, 5 missed grasps, 3 wrong receptacle). The gripper-swap cell (600 demonstrations, the main job's levers) alike: `clean` 32/35, 9/11, 0/4, its 9 failures 4 wrong objects and 5 wrong receptacles. The same layouts fail under every preset. Until now the breakdown counted only same-colour objects, never receptacles, and the referrals named other objects in place of the target only: no training signal ever asked for a receptacle's shape, and the policy places on whichever same-colour receptacle its map peaks on (in the 3 `clean` places on the wrong one, the larger of the two: a plate for a pad, a bowl for a plate). In the demonstrations such layouts are a quarter of the episodes for an object (516 of 2000) and a fifteenth for a receptacle (131).

    - **Referrals that name the look-alikes do not fix them at 600 demonstrations, and slow the rest** (`referral 0.5 + related + look-alikes 1.0 x3`: `fit.data.referral_related=true`, a place's referrals also name the scene's other receptacles in place of its own; `fit.data.referral_lookalikes=1.0`, a sub-task with a same-colour stand-in of another shape names that one in every referral; `fit.data.lookalike_repeat=3`, those sub-tasks' frames drawn three times per epoch; on the gripper-swap cell's levers, `+experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_lookalikes`, 600 demonstrations, 3000 steps; 2026-12-25, 1 thread beside the 2000-demonstration cell on the faster AMD EPYC (Zen 5): 27.8 min of training steps at 57.6 samples/s, 35.4 min for the command on the collected data). Three ways to show the look-alikes more often, in one cell: on 100 of the episodes the draw makes 231 look-alike referrals of 740 samples with one, against 47 of 624. 39/37/37/36/34/21 of 50 against the gripper-swap cell's 41/41/38/36/38/29: `clean` -0.04 [-0.20, +0.12], `distractors` -0.08 [-0.24, +0.08], `camera` -0.08 [-0.25, +0.10], `all` -0.16 [-0.34, +0.03]. The look-alike layouts did not move (`clean` 9/11 with a same-colour object, 0/4 with a same-colour receptacle, as before) and the others lost (30/35 against 32/35; `all` 17/35 against 22/35). Rollouts (20 episodes) 6 -> 14 /20 clean and 4 -> 8 /20 `all` at steps 1000 / 2000 (the gripper-swap cell 9 -> 16 and 6 -> 13): slower, as every referral lever was at this scale. Why it cannot reach the receptacles: the draw's own layouts hold a same-colour receptacle in 38 of the 600 episodes, so the related look-alike referrals are 9 of 740. The 2000-demonstration cell with the same levers (below) is where they pay.

    - **Look-alike layouts in the demonstrations leave the success where it was at 600 demonstrations** (`collect look-alike layouts 0.5`: `collect.lookalikes=0.5`, in half the episodes one distractor takes the colour of the named object of its kind, the target's or the receptacle's, and keeps another shape, the rest of the layout, its looks and the expert's plan the seed's own; on the gripper-swap cell's levers with plain referrals, `+experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_lookalike_layouts`, 600 demonstrations, 3000 steps; 2026-12-25, 1 thread at `nice 10` beside the 2000-demonstration cell on the faster AMD EPYC (Zen 5): 30.4 min of training steps at 52.6 samples/s, 52.2 min for the command with its collect). 242 of the 600 layouts got one (184 objects, 58 receptacles), so 96 episodes hold a same-colour receptacle (38 before) and 338 a same-colour object (154). 40/40/38/38/38/24 of 50 against the gripper-swap cell's 41/41/38/36/38/29: `clean` -0.02 [-0.17, +0.14], `lighting` +0.04 [-0.13, +0.21], `all` -0.10 [-0.28, +0.09]. The evaluation's look-alike layouts barely moved: `clean` 8/11 with a same-colour object (9/11), 1/4 with a same-colour receptacle (0/4), 31/35 without (32/35); its failures 5 wrong objects, 3 wrong receptacles, 2 missed grasps. Rollouts (20 episodes) 7 -> 15 /20 clean and 4 -> 11 /20 `all` at steps 1000 / 2000 (9 -> 16 and 6 -> 13): at this budget the harder demonstrations are imitated no better, and whether they pay where the policy has converged is the 2000-demonstration question.

    - **At 2000 demonstrations referrals that name the look-alikes give the best cell on every preset but `lighting`, and `all` 0.76 meets the issue's 70 %** (`referral 0.5 + related + look-alikes 1.0 x3` on the robot-table recipe: 2000 demonstrations, 8000 steps, EMA, ensemble; `+experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_lookalikes`; 2026-12-25, 1 thread beside the 600-demonstration cells on the faster AMD EPYC (Zen 5): 74.5 min of training steps at 57.2 samples/s, 104.1 min for the command on the collected data; alone with 2 threads the recipe's steps ran at 84.1 samples/s). 44/45/45/41/45/38 of 50 against the robot-table recipe's 41/42/44/42/42/34: `clean`, `distractors`, `camera` +0.06 [-0.08, +0.20], `table` +0.02 [-0.11, +0.15], `lighting` -0.02 [-0.17, +0.13], `all` +0.08 [-0.10, +0.25]; against table 0's full-view recipe (48/33/20/16/26/4) `all` **+0.68 [+0.51, +0.79]**, `table` and `lighting` **+0.50**, `camera` **+0.38 [+0.21, +0.53]**, `distractors` **+0.24 [+0.08, +0.39]**, `clean` -0.08 [-0.20, +0.03]. What moved is what the lever was for: summed over the six presets (the same 50 layouts each), the layouts with a same-colour object went from 43 to 54 successes of 66 and those with a same-colour receptacle from 5 to 8 of 24, while the others stayed (197 and 196 of 210). `clean`: 33/35 without a look-alike, 9/11 with a same-colour object, 2/4 with a same-colour receptacle; its 6 failures 2 wrong objects, 2 wrong receptacles, 1 missed grasp, 1 missed place. `all`: 29/35, 8/11, 1/4. Rollouts (20 episodes, EMA weights) 17 -> 18 -> 19 /20 clean and 12 -> 16 -> 17 /20 `all` at steps 2000 / 4000 / 6000 (the recipe 12 -> 17 -> 17 and 12 -> 14 -> 17): at this scale the harder referrals do not slow learning, where at 600 demonstrations and 3000 steps they did (above). Issue 25's strong-recipe targets now hold for `all` and three single presets (0.90), not for `lighting` (0.82) and `clean` (0.88 against 95 %).

    **Next:** the best cell is the robot-table recipe with referrals that name the look-alikes (44/45/45/41/45/38 at 2000 demonstrations): `all` 0.76 and `distractors`, `table`, `camera` 0.90 meet the issue's targets, `lighting` 0.82 and `clean` 0.88 do not. Its failures are still the look-alikes' (`clean`: 4 of 6 on layouts with a same-colour object or receptacle, 2 of 4 same-colour-receptacle layouts lost), so in order: (1) more look-alikes at 2000 demonstrations, where referral levers pay: the look-alike layouts in the demonstrations (`collect.lookalikes`, level at 600: 40/40/38/38/38/24) beside these referrals, which then have about three times the same-colour receptacles to name; (2) `lighting`, the one preset the lever did not lift (its failures 5 wrong objects of 9: the look-alikes under another light); (3) the main job, whose 600-demonstration budget is where every referral lever so far slowed learning (the look-alike referrals 39/37/37/36/34/21 against 41/41/38/36/38/29); (4) the earlier items, kept: recovery after a missed grasp (recorded misses re-grasp at 600 demonstrations without a net gain, seldom at 2000), a cheaper step for the slower EPYC, the gripper swap at 2000 demonstrations, the 6000-step convergence cell (`shift_all_referral_window_top_swap_ray_lift fit.steps=6000`, planned, not run). Earlier levers, kept as measured: mixing by predicted precision (`ray wrist precision`) trusted the ray beyond 15 cm; both lifts in one gate (`plain and from the gripper`) switched by distance, not shift, and the gripper jitter softened that switch; the ray with both cameras swapped (`+experiment=shift_all_referral_window_top_swap_both_ray`) is planned, not run.
- name: shift_diagnosis
  results: shift
  title: '1b. Why each preset fails: the oracle, the policy, and where its focus backbone looks'
  source: 'issue 25: perception or control?'
  rows: [views, augment, collect, robot, reads, position_weight, object_embedding, text, image, referral, window, swap, ray, demos, steps]
  per_preset: [clean, distractors, table, lighting, camera, all]
  columns:
    - {header: success, metric: success}
    - {header: 'top target px', metric: 'loc_px:top'}
    - {header: 'wrist target px', metric: 'loc_px:wrist'}
    - {header: 'target 3-D cm', metric: 'loc_cm:target'}
    - {header: 'target 3-D cm, grasping', metric: 'loc_cm:target@grasp'}
    - {header: 'related 3-D cm', metric: 'loc_cm:related'}
  order:
    views: [oracle, full, +masked, +crop, triplets]
    augment: [none, object, photo+geo, object+photo+geo, object+robot table+photo+geo]
    collect: [clean, randomised, recorded misses 0.3, look-alike layouts 0.5]
  planned:
    - [oracle, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, none, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 6000]
    - [full, object+photo+geo, clean, false, positions/keypoints, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, 5, 0.0, none, 2000, 8000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, 0.0, none, 2000, 8000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 2000, 8000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift, 2000, 8000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 2000, 8000]
    - [full, object+robot table+photo+geo, recorded misses 0.3, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 2000, 8000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5 + related + look-alikes 1.0 x3, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 2000, 8000]
    - [full, none, randomised, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.0, 0, 0.0, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, both 0.3, none, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist precision, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift, 600, 6000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift from the gripper, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 600, 3000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper, 600, 3000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+robot table+photo+geo, recorded misses 0.3, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+robot table+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5 + related + look-alikes 1.0 x3, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+robot table+photo+geo, look-alike layouts 0.5, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5 gripper 13, wrist 0.3, wrist + top lift from the gripper with gripper swap 0.5, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift plain and from the gripper, 600, 3000]
    - [full, object+photo+geo, clean, true, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, wrist + top lift plain and from the gripper with gripper jitter 0.3, 600, 3000]
    - [full, object+photo+geo, clean, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, both 0.3, wrist, 600, 3000]
    - [full, object+photo+geo, randomised, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 600, 3000]
    - [full, object+photo+geo, randomised, false, all/slots, 1.0, 0.0, frozen, 96x128, 0.5, top 5, wrist 0.3, none, 2000, 8000]
  reproduce:
    - .venv/bin/python -m train -m +experiment=shift_oracle,shift_full,shift_randomised,shift_all_referral_window_top_swap_randomised,shift_all_referral_window_top_swap_both,shift_all_referral_window_top_swap_ray,shift_all_referral_window_top_swap_ray_precision,shift_all_referral_window_top_swap_ray_lift,shift_all_referral_window_top_swap_ray_lift_relative,shift_all_referral_window_top_swap_ray_lift_relative_gripper_window,shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table,shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap,shift_all_referral_window_top_swap_ray_lift_both,shift_all_referral_window_top_swap_ray_lift_both_jitter,shift_all_referral_window_top_swap_both_ray
    - .venv/bin/python -m train -m +experiment=shift_all fit.steps=6000
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift fit.steps=6000
    - .venv/bin/python -m train -m +experiment=shift_all_positions
    - .venv/bin/python -m train -m +experiment=recipe_referral_window
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_retry
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_retry
    - .venv/bin/python -m train -m +experiment=recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_lookalikes
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_lookalikes
    - .venv/bin/python -m train -m +experiment=shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap_lookalike_layouts
    - .venv/bin/python -m train -m +experiment=recipe_randomised
  notes: >-
    The cells of table 1 for the oracle, the full-view baseline, every augmentation at 6000 steps, the decoder that reads positions only and the second scale with referrals and windowed keypoints (on both cameras, on the top camera only, and with the wrist swap), and the two cells on domain-randomised demonstrations (`collect` randomised), one row per preset. Pixel columns: the focus
    backbone's keypoint of the sub-task's target against the centroid of its true mask, median over every policy
    call where the target is in view (in brackets: the share 8 px or more off, two heat-map cells); 3-D columns: the
    position head's estimate against the true position, median in cm (in brackets: the share 2 cm or more off). The
    masks and positions are rendered for this measurement only (`eval.localisation=true`); the policy never sees
    them. A preset whose success falls while these errors stay at `clean`'s fails in control (the decoder reads
    appearance); one whose errors grow fails in finding the objects.

- name: oracle_precision
  title: '1c. How precise must perception be? The oracle rung reading positions that are off'
  source: 'issue 25: is the loss under shift the localisation error?'
  rows: [offset_m]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: grasp sub-task, metric: 'subtask:0', preset: clean}
    - {header: place sub-task, metric: 'subtask:1', preset: clean}
    - {header: steps to success, metric: steps, preset: clean}
  planned:
    - [0.0]
    - [0.01]
    - [0.02]
    - [0.03]
    - [0.04]
    - [0.06]
  reproduce:
    - .venv/bin/python -m train -m +experiment=oracle_precision eval.oracle_offset_m=0,0.01,0.02,0.03,0.04,0.06
  notes: >-
    Table 1's oracle export (true object positions, no pixels) on the same 50 clean layouts, every object position
    it reads moved by `offset_m` metres in a random horizontal direction (one direction per object and episode,
    `eval.oracle_offset_m`), align execution as in table 1. What it says (2026-12-21, 2-core AMD EPYC): the
    decoder that reads positions keeps 50/50 with every position 1 cm off and 46/50 at 2 cm, then falls off a cliff
    (17/50 at 3 cm, 12/50 at 4 cm, 0/50 at 6 cm), and it is the grasp that fails (grasp sub-task 0.38 at 3 cm): the
    fingers close beside the object. The focus policies' target estimates (table 1b) are 0.8-2.4 cm off at the
    median on clean, with a third to a half of the calls 2 cm or more off, and 4-8 cm on `all`, where this scale
    predicts 12/50 or fewer (measured: 14-18/50). So what is left under shift is the precision of the 3-D estimate;
    the decoder that reads the estimated positions only (table 1, `positions/keypoints`) did no better than the one
    that also reads appearance.

- name: tuning
  history: true  # the ResNet-18 era: every cell 0/50, no claim of either paper tested
  title: 0b. The ResNet-18 ACT, in distribution
  source: 'issue 7''s first rule: pick_place on `clean` should reach 90 %'
  rows: [demos, steps, backbone_lr, features, norm, distractors, image, cameras]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: grasp sub-task (clean), metric: subtask:0, preset: clean}
    - {header: steps to success, metric: steps, preset: clean}
  planned:
    - [75, 3000, 0.0001, layer4, frozen_bn, 3, 96x128, top+wrist]
    - [300, 3000, 0.0001, layer4, frozen_bn, 3, 96x128, top+wrist]
    - [75, 3000, 0.0001, layer4, frozen_bn, 0, 96x128, top+wrist]
    - [75, 3000, 0.0001, layer4, group, 3, 96x128, top+wrist]
    - [300, 6000, 0.0001, layer3, frozen_bn, 3, 48x64, top+wrist]
  reproduce:
    - .venv/bin/python -m train -m +experiment=tuning fit.steps=3000 collect.episodes=75,300
    - .venv/bin/python -m train -m +experiment=tuning fit.steps=3000 env.n_distractors=0 data_workdir=runs/ablations/data/pick_place_d75_aug0.0_s0_x0 workdir=runs/ablations/act/tuning_d75_s3000_blr0.0001_l4_x0
    - .venv/bin/python -m train -m +experiment=tuning fit.steps=3000 policy.vision.norm=group workdir=runs/ablations/act/tuning_d75_s3000_blr0.0001_l4_gn
    - .venv/bin/python -m train -m +experiment=tuning collect.episodes=300 fit.steps=6000 env.height=48 env.width=64 policy.vision.feature_layer=3 triplets.captions.visible_min_px=1 segment.min_area_for_jump=5 data_workdir=runs/ablations/data/pick_place_d300_aug0.0_s0_48x64 workdir=runs/ablations/act/tuning_d300_s6000_blr0.0001_l3_48x64
  notes: >-
    ACT (CPU size: dim 256, ResNet-18 from random weights, MiniLM text encoder with DoRA, TSA, BCA) trained on the
    triplets of `pick_place` demonstrations, evaluated on `clean` (the training distribution). `features`: the image
    tokens come from ResNet-18's layer4 (stride 32: 3×4 tokens per camera at 96×128, ACT's choice) or layer3 (stride
    16: 6×8). `norm`: the trunk's normalisation, frozen BatchNorm (ACT's, which with random weights is no
    normalisation at all) or GroupNorm (diffusion_policy's for a trunk trained from scratch). `distractors`: clutter
    objects besides the target and the receptacle, in training and evaluation alike (3 is the benchmark; 0 asks only
    where the two objects are). `image`: the cameras' resolution in collection and evaluation alike; at 48×64 layer3
    gives the same 3×4 tokens per camera as layer4 at 96×128 for a quarter of the trunk's pixels (36.0 against 18.5
    samples/s in the two 300-demonstration rows), so its 6000 steps took the time of the other's 3000.

- name: views
  history: true  # the ResNet-18 era: every cell 0/50, no claim of either paper tested
  title: 1. Object-centric views
  source: paper 002, Table 2
  rows: [demos, views]
  columns:
    - {header: clean, metric: success, preset: clean}
    - {header: distractors, metric: success, preset: distractors}
    - {header: table, metric: success, preset: table}
    - {header: lighting, metric: success, preset: lighting}
    - {header: camera, metric: success, preset: camera}
    - {header: all, metric: success, preset: all}
  order:
    views: [full, +masked, +crop, triplets, triplets+aug]
  planned:
    - [25, full]
    - [25, +masked]
    - [25, +crop]
    - [25, triplets]
    - [25, triplets+aug]
    - [75, full]
    - [75, +masked]
    - [75, +crop]
    - [75, triplets]
    - [75, triplets+aug]
  reproduce:
    - .venv/bin/python -m train -m +experiment=views_full,views_masked,views_crop,views_triplets,views_triplets_aug collect.episodes=25,75
  notes: >-
    ACT (CPU size, both cameras) trained on the full views only, full + masked, full + crop, all three views
    (`fit.data.views=sample`), and the triplets with appearance augmentation; evaluated with `execution=align`,
    offset 2, mask-head switching.

- name: execution
  title: '2. Chunk execution on the focus ACT (paper 002, Table 3)'
  source: 'issue 26: does distance-based chunk alignment make execution smoother?'
  rows: [policy, execution, offset]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: success (all), metric: success, preset: all}
    - {header: steps to success (clean), metric: steps, preset: clean}
    - {header: boundary jump (m), metric: jump, preset: clean}
    - {header: within-chunk jump (m), metric: within, preset: clean}
    - {header: boundary / within, metric: jump_ratio, preset: clean}
    - {header: jerk RMS (m/s³), metric: jerk, preset: clean}
  order:
    execution: [naive, ensemble, align, shift]
  planned:
    - [main job, naive, —]
    - [main job, ensemble, —]
    - [main job, align, 0]
    - [main job, align, 1]
    - [main job, align, 2]
    - [main job, align, 5]
    - [main job, align, 10]
    - [main job, shift, 0]
    - [main job, shift, 1]
    - [main job, shift, 2]
    - [main job, shift, 5]
    - [main job, shift, 10]
    - [strong recipe, naive, —]
    - [strong recipe, ensemble, —]
    - [strong recipe, align, 0]
    - [strong recipe, align, 1]
    - [strong recipe, align, 2]
    - [strong recipe, align, 5]
    - [strong recipe, align, 10]
    - [strong recipe, shift, 0]
    - [strong recipe, shift, 1]
    - [strong recipe, shift, 2]
    - [strong recipe, shift, 5]
    - [strong recipe, shift, 10]
    - [object-centric main job, naive, —]
    - [object-centric main job, ensemble, —]
    - [object-centric main job, align, 0]
    - [object-centric main job, align, 1]
    - [object-centric main job, align, 2]
  reproduce:
    - .venv/bin/python -m train -m +experiment=execution eval.execution=naive,ensemble
    - .venv/bin/python -m train -m +experiment=execution eval.execution=align,shift eval.offset=0,1,2,5,10
    - .venv/bin/python -m train -m +experiment=execution workdir=runs/shift/full_object+photo+geo_referral0.5_window5_d2000_s8000 'results.cell.policy=strong recipe' eval.execution=naive,ensemble
    - .venv/bin/python -m train -m +experiment=execution workdir=runs/shift/full_object+photo+geo_referral0.5_window5_d2000_s8000 'results.cell.policy=strong recipe' eval.execution=align,shift eval.offset=0,1,2,5,10
    - .venv/bin/python -m train -m +experiment=execution workdir=runs/demo 'results.cell.policy=object-centric main job' eval.execution=naive,ensemble
    - .venv/bin/python -m train -m +experiment=execution workdir=runs/demo 'results.cell.policy=object-centric main job' eval.execution=align eval.offset=0,1,2
  notes: >-
    The full-view main job's export (600 demonstrations, 3000 steps, full views; `object_centric=none` since 2026-12-25) rolled out on the same 50 layouts per preset
    with each execution mode (`eval.execution`; align and shift look for i* in the chunk's first 5 steps,
    `eval.align_window`). naive: run the chunk's first 10 actions, then predict a new chunk. ensemble: predict every
    step and average the overlapping chunks' actions (ACT's temporal ensembling). align: start the new chunk at
    i* + offset, i* its action nearest the current end-effector position (paper 002). shift: like align, with the
    chunk first translated so that its i*-th action lands on the end effector. Boundary jump: mean change of the
    commanded end-effector target at the steps where a new chunk takes over; within-chunk: the same between
    consecutive steps of one chunk; their ratio is 1 for seamless chunks (ensembling re-plans every step: every step
    is a boundary, no ratio). Jerk: of the measured end-effector path. What the numbers say (2026-12-21, the fresh
    clone's export, 2-core AMD EPYC): paper 002's claim did not hold here, and the table says why. Our evaluation is
    synchronous (the simulator waits while the policy thinks), so a new chunk starts where the robot is: its first
    action is already the nearest one (i* = 0) and align with offset 0 is naive execution (40/50 both, boundary jump
    13 mm, ratio 1.5). Every offset above 0 skips that many actions of real motion (~7-8 mm each): the boundary jump
    grows with the offset (22, 33, 59, 85 mm at 1, 2, 5, 10), success falls (40, 38, 35, 18 of 50) and the steps to
    success shrink because the plan is fast-forwarded. Alignment pays where inference latency lets the robot move
    on while a chunk is computed (the paper's real robot), which this benchmark does not model. shift makes the
    boundary itself seamless (2 mm at offset 0) but moves the whole chunk, grasp point included, by the end
    effector's tracking error, and loses 8 episodes. Temporal ensembling ties the best success (40/50 clean, 3/50
    all) with a third of naive execution's jerk (3.7 against 9.8 m/s³), for a policy call every step (6.7 ms a step
    against 0.9 ms, 1 thread): the evaluation default is now `ensemble`. On the strong recipe's export
    (`+experiment=recipe_referral_window`: 2000 demonstrations, every augmentation, referrals, windowed keypoints,
    8000 steps, EMA; the same 50 layouts, 1 thread per sweep, 2026-12-22) the picture repeats at a higher level and
    on `all`: align 0 is naive execution (41/50 clean, 25/50 all, boundary jump 12 mm both); offsets 1 and 2 keep
    success (40/50, 28/50) while the boundary jump doubles and triples (24, 33 mm) and jerk rises (11.8, 13.5
    against 8.8 m/s³), and 5 and 10 lose it (38 and 16 of 50 clean); shift loses 10-15 episodes at every offset
    (26-31/50 at 0-2). Ensembling ties naive on success (38/50 clean, 26/50 all; clean -0.06 [-0.22, +0.10]) with
    less than half its jerk (3.9 m/s³), so the default stays. On the object-centric main job's export (the main job
    since 2026-12-25: table 1's levers, 40/50 clean and 30/50 all with ensembling; the same 50 layouts, 1 thread,
    evaluation only, 2026-12-25, the faster AMD EPYC) it is the same again: align 0 is naive execution (38/50 and
    28-29/50, boundary jump 12-13 mm), offsets 1 and 2 triple the boundary jump (23, 33 mm) and raise jerk (11.3,
    13.7 against 9.4 m/s³) for 40-41/50 clean and 26-29/50 all, and ensembling ties the best success with the least
    jerk (3.7 m/s³; naive against it: clean -0.04 [-0.20, +0.12]).

- name: switching_focus
  title: '3. Sub-task switching on the focus ACT (paper 003, Table 2d)'
  source: 'issue 26: does the mask head know when a sub-task is done?'
  rows: [policy, switching, threshold, window, steps]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: steps to success, metric: steps, preset: clean}
    - {header: plan finished, metric: plan_done, preset: clean}
    - {header: false switches, metric: false_switches, preset: clean}
    - {header: sub-task 1, metric: 'subtask:0', preset: clean}
    - {header: sub-task 2, metric: 'subtask:1', preset: clean}
    - {header: sub-task 3, metric: 'subtask:2', preset: clean}
    - {header: sub-task 4, metric: 'subtask:3', preset: clean}
  order:
    switching: [mask, fixed]
    steps: [—, mean, '-25 %', '+25 %']
  planned:
    - [main job (two_pick_place), mask, 0.75, 3, —]
    - [main job (two_pick_place), mask, 0.5, 3, —]
    - [main job (two_pick_place), mask, 0.9, 3, —]
    - [main job (two_pick_place), mask, 0.75, 1, —]
    - [main job (two_pick_place), mask, 0.75, 5, —]
    - [main job (two_pick_place), fixed, —, —, mean]
    - [main job (two_pick_place), fixed, —, —, '-25 %']
    - [main job (two_pick_place), fixed, —, —, '+25 %']
  reproduce:
    - .venv/bin/python -m train -m +experiment=switching_mask eval.policy_opts.completion_threshold=0.5,0.75,0.9
    - .venv/bin/python -m train -m +experiment=switching_mask eval.policy_opts.completion_n=1,5
    - .venv/bin/python -m train -m +experiment=switching_fixed,switching_fixed_short,switching_fixed_long
  notes: >-
    The main job's recipe trained on `two_pick_place` (4 sub-tasks: grasp, place, grasp, place; 400
    demonstrations, 4000 steps; the command is in configs/experiment/_switching.yaml), rolled out on the same 50
    clean layouts with each way of moving on. `mask`: the completion checker switches the instruction after
    `window` consecutive executed actions whose invalid probability is above `threshold`; `fixed`: after the
    demonstrations' mean sub-task length (32, 31, 34, 34 steps), or a quarter less or more. False switches: moves to
    the next sub-task before the env had seen the current one succeed, summed over the 50 episodes. Sub-task
    columns: the env's per-sub-task success rate. What the numbers say (2026-12-21, 2-core AMD EPYC): paper 003's
    claim holds here. The mask head's checker finishes 32-34/50 whatever its threshold (0.5-0.9) or window (1-5),
    against 17/50 for switching after the demonstrations' mean sub-task length (+0.32 [+0.12, +0.48]), 15/50 a
    quarter later and 0/50 a quarter sooner: the policy runs slower than the expert and unevenly, so a clock
    cuts the grasps and places short (100 of its 200 switches are false, 183 a quarter sooner) and every sub-task
    after the first pays for it (0.84, 0.66, 0.48, 0.38), while the checker's sub-task rates stay at 0.76-0.88.
    The checker's own false switches (31-35 of ~197) all fall in failed episodes (default: 0 in the 33 successes,
    32 in the 17 failures): when a grasp or a place fails, the mask head still calls the sub-task done and the
    policy moves on, so a failure is never retried. Its default (threshold 0.75, window 3) stays: the sweep is flat
    within one or two episodes.

- name: fusion
  title: '4. Encoders and fusion on the focus ACT (paper 003, Table 2b/c)'
  source: 'issue 26: does the instruction need DoRA, TSA and BCA to ground the named object?'
  rows: [text, tsa, bca]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: grasp sub-task (clean), metric: subtask:0, preset: clean}
    - {header: steps to success (clean), metric: steps, preset: clean}
    - {header: success (all), metric: success, preset: all}
  order:
    text: [frozen, dora, none]
    tsa: [true, false]
    bca: [true, false]
  planned:
    - [frozen, true, true]
    - [dora, true, true]
    - [none, true, false]
    - [frozen, false, true]
    - [frozen, true, false]
  reproduce:
    - .venv/bin/python -m train -m +experiment=fusion_frozen,fusion_dora,fusion_no_text,fusion_no_tsa,fusion_no_bca
  notes: >-
    The main job's data and budget (600 demonstrations, 3 distractors, 3000 steps, ensemble execution), one change
    per cell: the MiniLM's features frozen (the main job's default; its own export is this cell) or fine-tuned with
    DoRA, no instruction at all (BCA off with it), the focus backbone's temperature-scaled spatial attention off, the
    bidirectional cross-attention between visual and text tokens off. What the numbers say (2026-12-21, 2-core AMD
    EPYC): the instruction is what finds the named object among 3 look-alike distractors: without it the policy
    finishes 5/50 on `clean` against 40/50 (-0.70 [-0.80, -0.53]). TSA off (42/50, +0.04 [-0.11, +0.19]) and BCA
    off (41/50) change nothing measurable, and `all` is 3-6/50 in every cell: paper 003's TSA and BCA gains did not
    show on the focus ACT, whose FiLM layers already condition the heat maps on the instruction (that is where the
    grounding happens here, not in the encoder's attention). Defaults unchanged (frozen features, TSA and BCA on:
    removing them buys no measured success and would change every other table's policy). The MiniLM fine-tuned
    with DoRA (paper 003's setting) finished 44/50 on `clean` (+0.08 [-0.07, +0.23] against frozen) and 5/50 on
    `all` (+0.04 [-0.08, +0.16]), at 39 samples/s against the frozen cells' 66-70 (1 thread each beside another
    fit): the direction paper 003 reports, not separable from chance at 50 episodes, for 1.7x the step time; the main
    job keeps the frozen features (its 25-minute budget), and the shift table measures DoRA with every augmentation
    (`text dora`). Where the episodes fail (`scripts/diagnose_failures.py`, 50 `clean` episodes of each export with
    `eval.localisation=true`): frozen, 10 failures whose first grasp estimate is 8.5 cm off (40 % nearer another
    object) on layouts with 0.50 distractors of the target's colour (successes: 0.17); DoRA, 6 failures, 0.67 (0.18):
    both find the colour and confuse the shape, DoRA on fewer layouts without a same-colour distractor (2 of ~38
    against 5).

- name: aloha
  title: '6. A second world: gym-aloha''s transfer cube, the pipeline unchanged'
  source: 'issue 27: do the defaults work on a world no one here wrote, against LeRobot''s own ACT?'
  rows: [policy, demos, shift, switching, execution]
  columns:
    - {header: success, metric: success, preset: 'data.aloha.env:objmask/AlohaTransferCube-v0'}
    - {header: right arm lifts the cube, metric: 'subtask:0', preset: 'data.aloha.env:objmask/AlohaTransferCube-v0'}
    - {header: hand-over, metric: 'subtask:1', preset: 'data.aloha.env:objmask/AlohaTransferCube-v0'}
    - {header: steps to success, metric: steps, preset: 'data.aloha.env:objmask/AlohaTransferCube-v0'}
  order:
    policy: [focus ACT, LeRobot ACT]
    shift: [clean, table, lighting, all]
    switching: [mask, fixed]
    execution: [ensemble, naive]
  planned:
    - [focus ACT, 50, clean, mask, ensemble]
    - [focus ACT, 50, all, mask, ensemble]
    - [focus ACT, 50, clean, mask, naive]
    - [focus ACT, 50, clean, fixed, ensemble]
    - [LeRobot ACT, 50, clean, —, its own]
    - [LeRobot ACT, 50, all, —, its own]
  reproduce:
    - .venv/bin/python -m train -m +experiment=aloha_transfer_cube
    - .venv/bin/python -m train -m +experiment=aloha_shift eval.env_kwargs.shift=all
    - .venv/bin/python -m train -m +experiment=aloha_shift eval.env_kwargs.shift=clean eval.execution=naive
    - .venv/bin/python -m train -m +experiment=aloha_fixed_switching eval.env_kwargs.shift=clean
    - .venv/bin/python -m train -m +experiment=aloha_lerobot_act eval.env_kwargs.shift=clean,all
  notes: >-
    The README's section "A second world" has the commands and what each piece is. 50 scripted demonstrations
    (data/aloha/expert.py, 45 trained on, 5 held out) from the top camera at 96x128, evaluated in gym-aloha's own
    task on 50 layouts neither policy saw, clean and under the env's own re-colourings (the demonstrations are all
    clean). Success: gym-aloha's reward 4 (the left gripper holds the cube off the table); right arm lifts the cube:
    the first sub-task's success (reward 2 or more); hand-over: the second's. Both policies trained side by side,
    one thread each, for the same wall time on a 2-core AMD EPYC (2026-12-22): focus ACT (the full-view main job's policy,
    50-step chunks) 8000 steps x 32 in 44 min (34 min of steps at 125 samples/s, the rest three 10-episode rollouts);
    LeRobot's ACT (its defaults, no ImageNet weights) 1000 steps x 8 in 47 min (3 samples/s: its 52M parameters at
    one thread). Jumps and jerk are not shown: this world's state is 14 joint angles, not an end-effector position (evaluations since 2026-12-22 do not measure them where the env declares no end effector).
    What the numbers say: neither policy solves the task at this budget; issue 27's target (80 %) is far. Both lift the
    cube about as often (focus ACT 9/50, LeRobot's 10/50), and ours hands over none of them with its defaults.
    Placing the failure: perception holds in distribution (the heat maps' keypoint 0.6 px from the cube's mask
    centroid on the 5 held-out demonstrations), and the action loss was still falling (L1 0.047 / 0.030 / 0.023
    train, 0.044 / 0.035 / 0.029 held out at 4000 / 6000 / 8000 steps: under-trained, and starting to over-fit 45
    demonstrations), so the grasp is a control failure: in the evaluation video's first episode the right gripper
    reaches the cube late and beside it. The hand-over is lost to sub-task switching: switched on the
    demonstrations' clock (`fixed`, 180 steps then the hand-over) 4 of the 9 lifts end in success (4/50 against
    0/50 with the mask head, which declared the hand-over done unsucceeded in all 9 lifted episodes, after which
    the wrapper holds the arms still); 25-step chunks without ensembling (`naive`) lift more (13/50) and hand 3
    over. LeRobot's ACT, at 1000 steps, handed 2 over under `all` and none clean. These differences are a few
    episodes each (intervals overlap). The fit resumed towards 16000 steps (cosine restarted at step 8000:
    runs/aloha/fit/checkpoints/008000 copied into runs/aloha_long/fit/checkpoints, then `+experiment=aloha_transfer_cube
    stage=fit workdir=runs/aloha_long data_workdir=runs/aloha fit.steps=16000`, stopped after 14000) gave 0/10, 1/10
    and 0/10 in rollouts at 10000, 12000 and 14000 steps (1, 3 and 1 lifts): more steps alone did not move it within
    this session.

- name: chunking
  history: true  # the ResNet-18 era: every cell 0/50, no claim of either paper tested
  title: 2. Chunk execution
  source: paper 002, Table 3
  rows: [execution, offset]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: grasp sub-task, metric: subtask:0, preset: clean}
    - {header: boundary jump (m), metric: jump, preset: clean}
    - {header: within-chunk jump (m), metric: within, preset: clean}
    - {header: jerk RMS (m/s³), metric: jerk, preset: clean}
  order:
    execution: [naive, ensemble, align]
  planned:
    - [naive, —]
    - [ensemble, —]
    - [align, 1]
    - [align, 2]
    - [align, 5]
    - [align, 10]
  reproduce:
    - .venv/bin/python -m train -m +experiment=chunking_baselines eval.execution=naive,ensemble
    - .venv/bin/python -m train -m +experiment=chunking eval.offset=1,2,5,10
  notes: >-
    One trained policy rolled out with each execution mode on paired layouts (the presets' default is table 1's
    triplets run at 75 demonstrations; a cell whose command sets `workdir=` used that run instead:
    `runs/ablations/act/tuning_d75_s3000_blr0.0001` is table 0's 3000-step layer4 run, a folder `+experiment=tuning
    fit.steps=3000` now names `..._l4`). Boundary jump: mean change of the commanded end-effector target at the
    steps where a new chunk takes over; within-chunk: the same between consecutive steps of one chunk (temporal
    ensembling re-plans at every step, so every step is a boundary and it has no within-chunk figure).

- name: switching
  history: true  # the ResNet-18 era: every cell 0/50, no claim of either paper tested
  title: 3. Sub-task switching
  source: paper 003, Table 2d
  rows: [policy, switching]
  columns:
    - {header: success (clean), metric: success, preset: clean}
    - {header: steps to success, metric: steps, preset: clean}
    - {header: sub-task 1, metric: subtask:0, preset: clean}
    - {header: sub-task 2, metric: subtask:1, preset: clean}
    - {header: sub-task 3, metric: subtask:2, preset: clean}
    - {header: sub-task 4, metric: subtask:3, preset: clean}
    - {header: plan finished, metric: plan_done, preset: clean}
  order:
    policy: [act, pi]
    switching: [mask, fixed]
  planned:
    - [act, mask]
    - [act, fixed]
    - [pi, mask]
    - [pi, fixed]
  reproduce:
    - .venv/bin/python -m train -m +experiment=switching eval.switching=mask,fixed
    - .venv/bin/python -m train -m +experiment=switching policy=pi eval.switching=mask,fixed
  notes: >-
    `two_pick_place` (4 sub-tasks). `mask`: the completion checker switches the instruction after 3 consecutive
    executed actions with invalid probability > 0.75; `fixed`: after the expert's mean sub-task length
    (`eval.policy_opts.steps_per_subtask`). Sub-task columns: the env's per-sub-task success rate.

- name: encoders
  history: true  # the ResNet-18 era: every cell 0/50, no claim of either paper tested
  title: 4. Encoders and fusion
  source: paper 003, Table 2b/c
  rows: [text, tsa, bca]
  columns:
    - {header: clean, metric: success, preset: clean}
    - {header: all, metric: success, preset: all}
  order:
    text: [dora, frozen, none]
    tsa: [true, false]
    bca: [true, false]
  planned:
    - [dora, true, true]
    - [frozen, true, true]
    - [none, true, false]
    - [dora, false, true]
    - [dora, true, false]
  reproduce:
    - .venv/bin/python -m train -m +experiment=encoders_dora,encoders_frozen,encoders_none,encoders_no_tsa,encoders_no_bca
  notes: >-
    ACT on table 1's 75-demonstration triplets: the text encoder fine-tuned with DoRA, frozen, or absent (no
    instruction); temperature-scaled spatial attention (TSA) off; bidirectional cross-attention (BCA) off.

- name: pi
  history: true  # the ResNet-18 era: every cell 0/50, no claim of either paper tested
  title: 5. π-style policy beside ACT
  source: settings of tables 1 and 3
  rows: [task, policy]
  columns:
    - {header: clean, metric: success, preset: clean}
    - {header: distractors, metric: success, preset: distractors}
    - {header: table, metric: success, preset: table}
    - {header: lighting, metric: success, preset: lighting}
    - {header: camera, metric: success, preset: camera}
    - {header: all, metric: success, preset: all}
    - {header: steps to success, metric: steps, preset: clean}
  order:
    task: [pick_place, two_pick_place]
    policy: [act, pi]
  planned:
    - [pick_place, act]
    - [pick_place, pi]
    - [two_pick_place, act]
    - [two_pick_place, pi]
  reproduce:
    - .venv/bin/python -m train -m +experiment=pi_pick_place policy=act_resnet,pi
    - .venv/bin/python -m train -m +experiment=pi_two_pick_place policy=act_resnet,pi
  notes: >-
    The CPU-demo π policy (tiny SigLIP tower, MiniLM with DoRA, 3-layer expert, 10 Euler steps) and ACT, same data,
    same training budget, same evaluation.
