"""Why did the failed episodes fail? (evaluation/failures.py)

    .venv/bin/python scripts/diagnose_failures.py EVAL_DIR [--kind grasp]

EVAL_DIR is an evaluation folder written with `eval.localisation=true` (it holds localisation.jsonl). Prints, per
preset, the successful and the failed episodes side by side: the first grasp call's 3-D target error and how often
it lay nearer another object, the top camera's keypoint error, the last grasp call's error, and how many of the
target's look-alikes (same colour, same shape) their layouts held, and the share of the approach's grasp calls whose
estimate lay nearer the gripper than the target ("at gripper"); writes EVAL_DIR/failures.json. Then, per preset, each
failed episode's cause (wrong object, missed grasp, never placed, wrong receptacle, dropped, missed place) and the
successes per layout kind (no look-alike, a same-colour object, a same-colour receptacle beside the named ones);
writes EVAL_DIR/failure_causes.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()

from evaluation.failures import CAUSES, LAYOUTS, failure_breakdown, failure_causes  # noqa: E402


def _fmt(value, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("eval_dir", type=Path)
    parser.add_argument("--kind", default="grasp", help="the sub-task kind whose calls are read (default: grasp)")
    args = parser.parse_args(argv)
    try:
        result = failure_breakdown(args.eval_dir, args.kind)
        causes = failure_causes(args.eval_dir)
    except (FileNotFoundError, ValueError) as error:
        parser.error(str(error))
    print(
        "preset       outcome  episodes  first cm  first wrong-object  first top px  last cm  same-colour  same-shape"
        "  at gripper  same-colour receptacle"
    )
    for preset, rows in result.items():
        for outcome, s in rows.items():
            print(
                f"{preset:12s} {outcome:8s} {s['episodes']:8d}  {_fmt(s['first_cm']):>8s}  "
                f"{_fmt(s['first_wrong_object'], 2):>18s}  {_fmt(s['first_top_px']):>12s}  {_fmt(s['last_cm']):>7s}  "
                f"{_fmt(s['same_colour_distractors'], 2):>11s}  {_fmt(s['same_shape_distractors'], 2):>10s}"
                f"  {_fmt(s['approach_at_gripper'], 2):>10s}  {_fmt(s['same_colour_receptacles'], 2):>22s}"
            )
    path = args.eval_dir / "failures.json"
    path.write_text(json.dumps(result, indent=2))
    print(f"[diagnose] {path}")
    print("\npreset       " + "  ".join(f"{c:>16s}" for c in CAUSES) + "  | " + "  ".join(f"{k:>22s}" for k in LAYOUTS))
    for preset, row in causes.items():
        split = [f"{v['successes']}/{v['episodes']}".rjust(22) for v in row["layouts"].values()]
        print(f"{preset:12s} " + "  ".join(f"{n:16d}" for n in row["causes"].values()) + "  | " + "  ".join(split))
    path = args.eval_dir / "failure_causes.json"
    path.write_text(json.dumps(causes, indent=2))
    print(f"[diagnose] {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
