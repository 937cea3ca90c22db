"""Every benchmark row of this tree beside the same row of another checkout (the previous commit), in one run.

``python benchmarks/compare.py --before DIR`` runs each ``bench_*.py`` of ``run_all.SCRIPTS`` twice, each time
in a fresh process: first the script of ``DIR`` on the sources of ``DIR`` (``DIR/src`` first on the path),
then this tree's on its own sources, so that the two runs of a script are as close in time (and in the
machine's load) as they can be. It prints one table: each row's figure before and after, their ratio, and
whether the row's target holds in both; rows that exist in only one tree are listed as such. Exit status 1
when a row that held before does not hold now, or a row disappeared. ``git worktree add /tmp/before HEAD~1``
makes the other checkout.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from run_all import SCRIPTS, number

HERE = Path(__file__).resolve().parent
TREE = HERE.parent


def rows_of(tree: Path, script: str, out: Path) -> list[dict]:
    """The rows of ``tree``'s benchmark ``script``, run on ``tree``'s sources in a fresh process."""
    out.unlink(missing_ok=True)
    env = dict(os.environ, SHAKETABLE_BENCH_RESULTS=str(out), PYTHONUNBUFFERED="1",
               PYTHONPATH=os.pathsep.join([str(tree / "src"), str(tree / "benchmarks")]))
    proc = subprocess.run([sys.executable, str(tree / "benchmarks" / f"{script}.py")], env=env, cwd=tree,
                          capture_output=True, text=True)
    if proc.returncode not in (0, 1):
        sys.stderr.write(proc.stderr[-2000:])
    return [json.loads(line) for line in out.read_text(encoding="utf-8").splitlines()] if out.exists() else []


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", required=True, type=Path, help="the other checkout (e.g. the previous commit)")
    parser.add_argument("--only", action="append", choices=SCRIPTS, metavar="NAME", help="run only this script")
    args = parser.parse_args(argv)
    before_tree = args.before.resolve()
    lines = [("figure", "before", "after", "after/before", "holds before", "holds after")]
    worse = []
    with tempfile.TemporaryDirectory() as tmp:
        for script in args.only or SCRIPTS:
            print(f"== {script}", flush=True)
            before = {r["figure"]: r for r in rows_of(before_tree, script, Path(tmp) / "before.jsonl")}
            after = {r["figure"]: r for r in rows_of(TREE, script, Path(tmp) / "after.jsonl")}
            for figure in list(before) + [f for f in after if f not in before]:
                b, a = before.get(figure), after.get(figure)
                if a is None:
                    worse.append(f"{figure}: gone")
                    lines.append((figure, number(b["ours"], b["unit"]), "(no row)", "-", str(b["holds"]), "-"))
                    continue
                if b is None:
                    lines.append((figure, "(no row)", number(a["ours"], a["unit"]), "-", "-", str(a["holds"])))
                    continue
                ratio = a["ours"] / b["ours"] if a["ours"] is not None and b["ours"] else None
                if b["holds"] and a["holds"] is False:
                    worse.append(f"{figure}: held before, not now")
                lines.append((figure, number(b["ours"], b["unit"]), number(a["ours"], a["unit"]),
                              "-" if ratio is None else f"{ratio:.3f}", str(b["holds"]), str(a["holds"])))
    widths = [max(len(line[i]) for line in lines) for i in range(len(lines[0]))]
    for k, line in enumerate(lines):
        print("  ".join(cell.ljust(w) for cell, w in zip(line, widths)).rstrip())
        if k == 0:
            print("  ".join("-" * w for w in widths))
    print("every row kept and holding" if not worse else "WORSE: " + "; ".join(worse))
    return 1 if worse else 0


if __name__ == "__main__":
    raise SystemExit(main())
