"""One row per benchmark figure: our value, the anchor's, the ratio, the target and whether it holds.

Each script makes a ``Reporter``, ``add``s its figures and returns ``finish()`` as its exit status
(1 when a target is missed). When ``SHAKETABLE_BENCH_RESULTS`` names a file, the rows are appended to
it as JSON lines; ``run_all.py`` collects them into one table, ``results.json`` and a figure.
"""

from __future__ import annotations

import json
import math
import os


class Reporter:
    def __init__(self, script: str):
        self.script = script
        self.rows = []

    def add(self, figure: str, *, ours, anchor=None, anchor_name: str = "", unit: str = "", ratio=None,
            target: str = "", holds: bool | None = None, note: str = "") -> None:
        self.rows.append({"script": self.script, "figure": figure, "ours": _num(ours), "anchor": _num(anchor),
                          "anchor_name": anchor_name, "unit": unit, "ratio": _num(ratio), "target": target,
                          "holds": None if holds is None else bool(holds), "note": note})

    def finish(self) -> int:
        path = os.environ.get("SHAKETABLE_BENCH_RESULTS")
        if path:
            with open(path, "a", encoding="utf-8") as fh:
                for row in self.rows:
                    fh.write(json.dumps(row) + "\n")
        missed = [r["figure"] for r in self.rows if r["holds"] is False]
        print("targets: all met" if not missed else f"targets MISSED: {'; '.join(missed)}")
        return 1 if missed else 0


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None
