# @package _global_
# wandb, offline: runs are written under DIR/fit/wandb; sync them yourself (`wandb sync`), or opt in to
# live syncing with fit.wandb_mode=online.
fit:
  logger: wandb
