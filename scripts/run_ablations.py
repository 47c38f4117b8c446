"""Run every results table's reproduce commands in order, then regenerate the README section.

    .venv/bin/python scripts/run_ablations.py --dry-run                   # print the commands
    .venv/bin/python scripts/run_ablations.py --tables views,chunking     # some tables
    .venv/bin/python scripts/run_ablations.py -- fit.steps=20000          # extra overrides for every cell

The commands are the ones the README lists under each table (benchmarks/tables.yaml, loaded by
evaluation/report.py), in table order, which is also the order their reuse needs (tables 2, 4 and 5 reuse
table 1's triplets run; table 5 reuses table 3's runs). Each cell records itself in
benchmarks/results/<table>.json when its evaluation ends.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from evaluation.report import TABLES  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", default="", help="comma-separated table names (default: all)")
    parser.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides appended to every command (after --)")
    args = parser.parse_args()
    names = [spec.name for spec in TABLES]
    wanted = [t for t in args.tables.split(",") if t] or names
    unknown = sorted(set(wanted) - set(names))
    if unknown:
        parser.error(f"unknown tables {unknown}; allowed: {', '.join(names)}")
    commands = [
        shlex.split(command) + list(args.overrides)
        for spec in TABLES
        if spec.name in wanted
        for command in spec.reproduce
    ]
    for words in commands:
        print("$ " + shlex.join(words), flush=True)
        if not args.dry_run:
            subprocess.run(words, cwd=ROOT, check=True)
    if not args.dry_run:
        subprocess.run([sys.executable, str(ROOT / "scripts" / "results_table.py")], cwd=ROOT, check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
