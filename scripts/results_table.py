"""Regenerate the README's results section and the plots from benchmarks/results/*.json.

    .venv/bin/python scripts/results_table.py            # rewrite README.md's section, write the PNGs
    .venv/bin/python scripts/results_table.py --check    # exit 1 if README.md disagrees with the JSON

The JSON files are written by the experiments themselves (`python -m train +experiment=...`, see
configs/experiment/); this script only formats them (evaluation/report.py).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from evaluation.report import plot_results, update_readme  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 when the README is stale")
    parser.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--readme", type=Path, default=ROOT / "README.md")
    args = parser.parse_args()
    changed = update_readme(args.readme, args.results, check=args.check)
    if args.check:
        if changed:
            print(f"{args.readme} is out of date with {args.results}; run scripts/results_table.py", file=sys.stderr)
            return 1
        print(f"{args.readme} agrees with {args.results}")
        return 0
    for path in plot_results(args.results, args.results / "plots"):
        print(path)
    print(f"{args.readme}: results section {'updated' if changed else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
