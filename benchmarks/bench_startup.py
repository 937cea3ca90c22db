"""A whole ``shaketable estimate`` process on a 1e3-sample CSV, from the shell prompt to its exit (issue 16's target:
within 0.4 s), for the default method ``sa`` and for ``ls``; anchor: a fresh ``python -c "import numpy"``, the floor
of any process that computes with numpy.

Every figure is the wall time of a fresh ``python -m shaketable estimate FILE --f0 5`` run by ``subprocess``: the
min and the median of ``BENCH_STARTUP_RUNS`` (default 15) runs, the cases taking turns, after one untimed run of
each (numba's cache of the compiled kernels and Python's bytecode are written by then, as after any first use of an
installed package). The children keep their bytecode in a temporary ``PYTHONPYCACHEPREFIX`` (an installed package
has its .pyc files; the source tree is not written to), even when ``PYTHONDONTWRITEBYTECODE`` is set here.
Informative rows: ``sa`` with the compiled kernel forced (numba's own start-up, which the small path avoids),
``python -c "import numpy, numba"`` and ``python -c pass``.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _report import Reporter

TARGET = 0.4  # s
RUNS = int(os.environ.get("BENCH_STARTUP_RUNS", "15"))
# The CLI in a process whose annealing runs compiled from the first move (numba loaded, as before issue 16's step).
COMPILED = ("import sys; import shaketable.estimators.sa as sa; sa.INTERPRETED_MOVES = 0; "
            "from shaketable.cli import main_entry; sys.argv[0] = 'shaketable'; main_entry()")


def wall(cases: dict, env: dict, runs: int = RUNS) -> dict:
    """Wall times [s] of ``runs`` fresh processes of each of ``cases`` (name -> argv), after one untimed run of
    each; the cases take turns, so that a change in the machine's load falls on all of them alike."""
    for argv in cases.values():
        subprocess.run(argv, env=env, check=True, capture_output=True)
    times = {name: [] for name in cases}
    for _ in range(runs):
        for name, argv in cases.items():
            t0 = time.perf_counter()
            subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[name].append(time.perf_counter() - t0)
    return times


def main() -> int:
    report = Reporter("startup")
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        record = Path(tmp) / "rec.csv"
        subprocess.run([sys.executable, "-m", "shaketable", "generate", str(record), "--duration", "1", "--fs", "1000",
                        "--noise-rms", "0.01", "--seed", "1"], env=env, check=True, capture_output=True)
        py = [sys.executable]
        estimate = py + ["-m", "shaketable", "estimate", str(record), "--f0", "5"]
        times = wall({"numpy": py + ["-c", "import numpy"], "sa": estimate, "ls": estimate + ["--method", "ls"]}, env)
        floor = min(times["numpy"])
        print(f"fresh python -c 'import numpy': min {floor:.3f} s, median {statistics.median(times['numpy']):.3f} s "
              f"({RUNS} runs)")
        report.add("fresh python -c 'import numpy' (min)", ours=floor, unit="s",
                   note=f"median {statistics.median(times['numpy']):.3f} s over {RUNS} runs: the floor of any numpy "
                        "process")
        for method in ("sa", "ls"):
            low, mid = min(times[method]), statistics.median(times[method])
            print(f"fresh shaketable estimate, 1e3-sample CSV, {method}: min {low:.3f} s, median {mid:.3f} s "
                  f"(target <= {TARGET} s; numpy's import {floor:.3f} s of it)")
            for how, value in (("min", low), ("median", mid)):
                report.add(f"fresh `shaketable estimate` 1e3-sample CSV, {method} ({how} of {RUNS})", ours=value,
                           anchor=floor, anchor_name="fresh python -c 'import numpy' (min)", unit="s",
                           ratio=value / floor, target=f"<= {TARGET} s", holds=value <= TARGET,
                           note=f"min {low:.3f} s, median {mid:.3f} s, max {max(times[method]):.3f} s")
        informative = {
            "fresh estimate, sa with the compiled kernel (numba loaded)":
                py + ["-c", COMPILED, "estimate", str(record), "--f0", "5"],
            "fresh python -c 'import numpy, numba'": py + ["-c", "import numpy, numba"],
            "fresh python -c pass": py + ["-c", "pass"],
        }
        for figure, values in wall(informative, env, runs=max(3, RUNS // 3)).items():
            print(f"{figure}: min {min(values):.3f} s, median {statistics.median(values):.3f} s")
            report.add(f"{figure} (min)", ours=min(values), unit="s", note=f"median {statistics.median(values):.3f} s")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
