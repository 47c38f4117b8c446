"""Evaluation, results and reporting: the room beside train/ (data -> models -> evaluation -> train -> scripts).

Named `evaluation`, not `evaluate`: Hugging Face's `evaluate` package is installed beside transformers in many
environments, and two top-level packages of one name shadow each other.

    config.py    eval.* (EvalConfig), its checks, the debug preset
    run.py       evaluate_policy(export folder, EvalConfig, EnvConfig, out) -> out/metrics.json
    envs.py      the envs and seeds of evaluation episodes
    rollout.py   one episode -> EpisodeResult
    episode.py   EpisodeResult: one episode's per-step records
    workers.py   the spawned rollout processes
    metrics.py   success + Wilson interval, jumps, jerk, latency
    media.py     episode videos, the trajectory plot
    results.py   results.* (ResultsConfig): a run's metrics recorded as a cell of benchmarks/results/<table>.json
    report.py    the README's result tables and plots, from benchmarks/results/ and benchmarks/tables.yaml
    diagnose.py  the first-chunk check of scripts/diagnose_layouts.py

`python -m train stage=evaluate` (train/stages.py: run_evaluate) and `scripts/evaluate.py` wrap run.py. Nothing
here imports train/: the trainer's progress rollouts call evaluate_policy, not the other way round.
"""
