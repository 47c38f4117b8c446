# hydra-submitit-launcher's local executor, with one fix: `python -m train -m hydra/launcher=local ...`
# Its default folder `.submitit/%j` races: the job's controller opens `<pid>/<pid>_0_log.out` before the
# launcher has created `<pid>/`, and under load the job dies with FileNotFoundError. Log files are already
# named by job id, so one shared folder, created before any job starts, loses nothing.
defaults:
  - submitit_local

submitit_folder: ${hydra.sweep.dir}/.submitit
