# Our Slurm preset on top of hydra-submitit-launcher: `python -m train -m hydra/launcher=slurm ...`
# (plain `hydra/launcher=submitit_slurm` works too, with the plugin's own defaults).
# tasks_per_node > 1 runs each job's fit under torch.distributed, one task per GPU.
defaults:
  - submitit_slurm

partition: null
timeout_min: 240
nodes: 1
tasks_per_node: 1
gpus_per_node: 1
cpus_per_task: 8
mem_gb: 64
# Re-queue on timeout: the job runs again and fit resumes from the workdir's last checkpoint.
max_num_timeout: 3
