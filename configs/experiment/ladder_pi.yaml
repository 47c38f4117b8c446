# @package _global_
# Table 0, the π-style policy's row (issue 17: "the π-style policy gets the encoder and its own table-0 row"): the
# main job's recipe (demonstrations, steps, lr, batch, localisation supervision) with policy=pi and its prefix's
# vision tower replaced by the focus backbone (its heat maps and position head supervised as in ACT; its tokens go to
# π's language model). π's config has no position teacher and no state input to the position head, so those labels
# are `none`. See _ladder.yaml.
defaults:
  - _ladder
  - override /policy: pi
policy:
  vision:
    backbone: focus
  localization:
    enabled: true
workdir: runs/ladder/pi_${results.cell.rung}_d${collect.episodes}_s${fit.steps}_x${env.n_distractors}_lr${fit.lr}
# An evaluation of the export with other Euler steps (eval.flow_steps) writes beside the export's own.
evaluate_dir: ${workdir}/evaluate${only_if:${eval.flow_steps},null,'',_euler${eval.flow_steps}}
results:
  cell:
    rung: pi pixels+loc
    teacher: none
    state: none
    # The Euler steps the evaluation integrated with: eval.flow_steps where set (an evaluation of the export with
    # other steps), else the export's flow.num_steps.
    euler: ${only_if:${eval.flow_steps},null,${policy.flow.num_steps},${eval.flow_steps}}
