"""Has a trained policy learned to find the object, or memorised its training layouts? (evaluation/diagnose.py)

    .venv/bin/python scripts/diagnose_layouts.py RUN_DIR [--layouts 20] [--export DIR] [--collect DIR] [--task T]

RUN_DIR is a `python -m train` workdir with `fit/` and `export/`; the collected demonstrations are found next to
the fit's dataset (`<dataset>/../collect`) unless --collect names them. Prints, per split (training / held-out /
evaluation layouts), how far the policy's first chunk lands from the noiseless expert's first steps and whether it
heads the same way; writes RUN_DIR/diagnose_first_chunk.json. The env (image size, cameras, distractors) and the
task family are the collection's, read from its meta/tabletop/info.json; --task overrides the family.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()

from evaluation.diagnose import first_chunk_check  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", type=Path)
    parser.add_argument("--layouts", type=int, default=20)
    parser.add_argument("--export", type=Path, default=None)
    parser.add_argument("--collect", type=Path, default=None)
    parser.add_argument("--task", default=None, help="task family (default: the collection's)")
    args = parser.parse_args(argv)
    fit_dir = args.run / "fit"
    settings = fit_dir / "settings.json"
    if not settings.is_file():
        parser.error(f"{settings} does not exist: RUN_DIR must be a workdir whose fit stage ran")
    collect = args.collect or Path(json.loads(settings.read_text())["dataset"]).parent / "collect"
    result = first_chunk_check(
        args.export or args.run / "export", collect, fit_dir, task=args.task, layouts=args.layouts
    )
    print(f"{'layouts':<11} {'n':>3} {'xy error over chunk (m)':>24} {'at chunk end (m)':>17} {'heading cos':>12}")
    for split, s in result.items():
        if s["layouts"]:
            print(
                f"{split:<11} {s['layouts']:>3} {s['xy_error_mean_m']:>24.3f} {s['xy_error_end_m']:>17.3f} "
                f"{s['heading_cos']:>12.2f}"
            )
    out = args.run / "diagnose_first_chunk.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
