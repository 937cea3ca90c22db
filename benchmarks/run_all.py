"""Run every benchmark, each in its own process, and report all their figures in one table.

Each ``bench_*.py`` runs under ``sys.executable`` with ``SHAKETABLE_BENCH_RESULTS`` naming a temporary
file, its own output streamed as it goes; then one table of every row is printed, and the rows are
written to ``results.json`` and drawn in ``results.png`` beside this file. A script that crashes is a
row that does not hold. Exit status 1 when any row does not hold. See docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from _report import Reporter

HERE = Path(__file__).resolve().parent
SCRIPTS = ["bench_sa", "bench_f0", "bench_tracking", "bench_plant", "bench_io", "bench_batch", "bench_sweep",
           "bench_trend", "bench_long", "bench_stream", "bench_startup"]
COLUMNS = ["figure", "ours", "anchor (name: value)", "ratio", "target", "holds"]


def run(name: str, results: Path) -> list[dict]:
    """Run one script, echoing its output; its rows, or one failing row when it crashed."""
    print(f"== benchmarks/{name}.py", flush=True)
    env = dict(os.environ, SHAKETABLE_BENCH_RESULTS=str(results), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, str(HERE / f"{name}.py")], env=env, stderr=subprocess.PIPE, text=True)
    tail = collections.deque(maxlen=20)
    for line in proc.stderr:  # stdout goes straight through; stderr is echoed and its end kept to name a crash
        sys.stderr.write(line)
        tail.append(line.strip())
    status = proc.wait()
    rows = [json.loads(line) for line in results.read_text(encoding="utf-8").splitlines()] if results.exists() else []
    if status == 0 and rows or status == 1 and any(r["holds"] is False for r in rows):
        return rows
    crash = next((line for line in reversed(tail) if line), "") if status > 0 else f"killed by signal {-status}"
    report = Reporter(name.removeprefix("bench_"))
    report.add(f"{name}.py ran to the end", ours=None, target="exit 0 or 1 with its rows",
               holds=False, note=f"exit status {status}, {len(rows)} rows: {crash or 'no error message'}")
    return rows + report.rows


def margin(row: dict) -> float | None:
    """The factor by which a row beats (> 1) or misses (< 1) a numeric target, or None.

    A target with a unit of its own (``< 2 s``) is on ``ours``; one in ``x`` or bare (``>= 1.8``) is on the
    ratio when the row has one, else on ``ours``.
    """
    m = re.fullmatch(r"([<>]=?)\s*([0-9.eE+-]+)\s*(\S*)", row["target"].strip())
    if not m:
        return None
    op, limit, suffix = m[1], float(m[2]), m[3]
    value = row["ratio"] if suffix in ("", "x") and row["ratio"] is not None else row["ours"]
    if value is None:
        return None
    high, low = (limit, value) if op.startswith("<") else (value, limit)
    return math.inf if low == 0 else high / low


def number(x, unit: str = "") -> str:
    text = "-" if x is None else f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"
    return text + (f" {unit}" if unit and x is not None else "")


def table(rows: list[dict]) -> str:
    cells = [[r["figure"], number(r["ours"], r["unit"]),
              (f"{r['anchor_name']}: {number(r['anchor'], r['unit'])}" if r["anchor"] is not None
               else r["anchor_name"] or "-"),
              number(r["ratio"]), r["target"] or "-", {True: "yes", False: "NO", None: "-"}[r["holds"]]]
             for r in rows]
    widths = [max(len(c) for c in col) for col in zip(COLUMNS, *cells)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(line, widths)).rstrip() for line in [COLUMNS, *cells]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def figure(rows: list[dict], path: Path) -> None:
    """One horizontal bar per row with a target: decades by which it beats (right) or misses (left) it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = [r for r in rows if r["holds"] is not None][::-1]  # first row at the top
    fig = Figure(figsize=(10.0, 1.2 + 0.32 * len(rows)), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for y, r in enumerate(rows):
        colour = "tab:green" if r["holds"] else "tab:red"
        m = margin(r)
        if m is None:  # not a numeric target (identical, never converged, crashed): a label only
            ax.text(0.0, y, " holds" if r["holds"] else " missed", va="center", color=colour, fontsize=8)
            continue
        x = max(-3.0, min(3.0, math.log10(m) if m > 0 else -math.inf))
        ax.barh(y, x, color=colour)
        ax.text(x, y, f" x{m:.3g} " if math.isfinite(m) else " inf ", va="center", fontsize=7,
                ha="left" if x >= 0 else "right")
    ax.axvline(0.0, color="black", lw=0.8)
    ax.set_yticks(range(len(rows)), [f"{r['figure']} ({r['target']})" for r in rows], fontsize=7)
    ax.set_xlim(-3.5, 3.5)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlabel("log10 of the factor by which the target is beaten (> 0) or missed (< 0), clipped at 3 decades")
    ax.set_title(f"shaketable benchmarks: {sum(r['holds'] for r in rows)} of {len(rows)} targets hold")
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", choices=SCRIPTS, metavar="NAME",
                        help=f"run only this script (repeatable): one of {', '.join(SCRIPTS)}")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.only or SCRIPTS:
            rows += run(name, Path(tmp) / f"{name}.jsonl")
    print(f"\n== all benchmarks: {len(rows)} rows\n{table(rows)}")
    results = {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
               "python": platform.python_version(), "cores": os.cpu_count(), "platform": platform.platform(),
               "rows": rows}
    (HERE / "results.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    figure(rows, HERE / "results.png")
    missed = [r["figure"] for r in rows if r["holds"] is False]
    print("written: benchmarks/results.json, benchmarks/results.png; "
          + ("all targets met" if not missed else f"{len(missed)} targets MISSED"))
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
