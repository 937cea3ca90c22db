"""A whole ``shaketable estimate`` process on a 1e3-sample CSV, from the shell prompt to its exit (issue 16's target:
within 0.4 s), for the default method ``sa`` and for ``ls``; anchor: a fresh ``python -c "import numpy"``, the floor
of any process that computes with numpy.

Every figure is the wall time of a fresh ``python -m shaketable estimate FILE --f0 5`` run by ``subprocess``, the
min and the median of ``BENCH_STARTUP_RUNS`` (default 15) runs, after one untimed run (numba's cache of the
compiled kernels and Python's bytecode are written by then, as after any first use of an installed package).
The children keep their bytecode in a temporary ``PYTHONPYCACHEPREFIX`` (an installed package has its .pyc
files; the source tree is not written to), even when ``PYTHONDONTWRITEBYTECODE`` is set here. Informative rows:
``sa`` with the compiled kernel forced (numba's own start-up, which the small path avoids), ``python -c pass``
and ``python -c "import numpy, numba"``.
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


def wall(argv: list[str], env: dict, runs: int = RUNS) -> list[float]:
    """Wall times [s] of ``runs`` fresh processes of ``argv`` (after one untimed run), each checked to succeed."""
    subprocess.run(argv, env=env, check=True, capture_output=True)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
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
        floor = wall(py + ["-c", "import numpy"], env)
        print(f"fresh python -c 'import numpy': min {min(floor):.3f} s, median {statistics.median(floor):.3f} s "
              f"({RUNS} runs)")
        report.add("fresh python -c 'import numpy' (min)", ours=min(floor), unit="s",
                   note=f"median {statistics.median(floor):.3f} s over {RUNS} runs: the floor of any numpy process")
        for method in ("sa", "ls"):
            argv = py + ["-m", "shaketable", "estimate", str(record), "--f0", "5", "--method", method]
            times = wall(argv, env)
            low, mid = min(times), statistics.median(times)
            print(f"fresh shaketable estimate, 1e3-sample CSV, {method}: min {low:.3f} s, median {mid:.3f} s "
                  f"(target <= {TARGET} s; numpy's import {min(floor):.3f} s of it)")
            for how, value in (("min", low), ("median", mid)):
                report.add(f"fresh `shaketable estimate` 1e3-sample CSV, {method} ({how} of {RUNS})", ours=value,
                           anchor=min(floor), anchor_name="fresh python -c 'import numpy' (min)", unit="s",
                           ratio=value / min(floor), target=f"<= {TARGET} s", holds=value <= TARGET,
                           note=f"min {low:.3f} s, median {mid:.3f} s, max {max(times):.3f} s")
        informative = [
            ("fresh estimate, sa with the compiled kernel (numba loaded)",
             py + ["-c", COMPILED, "estimate", str(record), "--f0", "5"]),
            ("fresh python -c 'import numpy, numba'", py + ["-c", "import numpy, numba"]),
            ("fresh python -c pass", py + ["-c", "pass"]),
        ]
        for figure, argv in informative:
            times = wall(argv, env, runs=max(3, RUNS // 3))
            print(f"{figure}: min {min(times):.3f} s, median {statistics.median(times):.3f} s")
            report.add(f"{figure} (min)", ours=min(times), unit="s", note=f"median {statistics.median(times):.3f} s")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
