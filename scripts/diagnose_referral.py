"""Does the focus backbone find the object its instruction names? (evaluation/referral.py)

    .venv/bin/python scripts/diagnose_referral.py EXPORT_DIR [--presets clean all] [--layouts 50] [--out FILE]

On the evaluation's first 50 layouts, at the first policy call, the first sub-task's instruction names its target
and then each other movable object of the scene in turn; prints per preset and camera how often the target heat
map's peak lies on the object named: the target itself, objects of another colour, objects of the target's colour
and another shape (in brackets: how often the keypoint the policy reads lies on it). Writes the numbers as JSON to
--out (default EXPORT_DIR/../evaluate/referral.json) under "presets", with the command and the machine.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()

from evaluation.referral import RELATIONS, referral_accuracy  # noqa: E402
from evaluation.results import machine_description  # noqa: E402


def _cell(s: dict) -> str:
    if not s["n"]:
        return "-"
    return f"{s['hits']:>4d}/{s['n']:<4d} = {s['rate']:.2f} ({s['keypoint_rate']:.2f})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("export_dir", type=Path)
    parser.add_argument("--presets", nargs="+", default=["clean"])
    parser.add_argument("--layouts", type=int, default=50)
    parser.add_argument("--task", default="pick_place")
    parser.add_argument("--distractors", type=int, default=3)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    if args.layouts < 1:
        parser.error(f"--layouts={args.layouts} must be >= 1")
    try:
        result = referral_accuracy(args.export_dir, args.presets, args.layouts, args.task, args.distractors)
    except (FileNotFoundError, ValueError) as error:
        parser.error(str(error))
    print("preset       camera  " + "  ".join(f"{r:>29s}" for r in RELATIONS))
    for preset, cams in result.items():
        for cam, by in cams.items():
            cells = [_cell(by[r]) for r in RELATIONS]
            print(f"{preset:12s} {cam:7s} " + "  ".join(f"{c:>29s}" for c in cells))
    out = args.out or args.export_dir.resolve().parent / "evaluate" / "referral.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    given = argv if argv is not None else sys.argv[1:]
    record = {
        "command": " ".join([".venv/bin/python scripts/diagnose_referral.py", *given]),
        "machine": machine_description(),
        "date": time.strftime("%Y-%m-%d"),
        "layouts": args.layouts,
        "presets": result,
    }
    out.write_text(json.dumps(record, indent=2))
    print(f"[diagnose] {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
