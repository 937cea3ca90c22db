"""Instructions a fresh ``shaketable estimate`` process executes, counted by valgrind: start-up without the noise.

``python benchmarks/startup_instructions.py [--before DIR]`` counts the user-space instructions (cachegrind's
``I refs``) of fresh processes on a 1e3-sample CSV: ``import numpy`` (the floor), ``import shaketable``, and
``shaketable estimate rec.csv --f0 5 --seed 1`` with ``sa`` and ``ls``, for this tree and, with ``--before``, for
another checkout beside it. Wall time on a shared 2-core VM moves by 10-30 % from run to run; the count moves by
well under 0.1 % (hash seed, BLAS threads and the annealer's seed fixed), so a change of 1 % in the start-up shows.
Each process runs once untimed first (its bytecode written, as after any first use). Not part of ``make bench``:
it needs valgrind, and each count takes about 10 s.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

TREE = Path(__file__).resolve().parent.parent


def count(tree: Path, args: list[str], env: dict[str, str]) -> int:
    """The instructions of one fresh ``python args`` on ``tree``'s sources."""
    env = dict(env, PYTHONPATH=str(tree / "src"))
    subprocess.run([sys.executable, *args], env=env, check=True, capture_output=True)  # bytecode written
    proc = subprocess.run(["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
                           sys.executable, *args], env=env, capture_output=True, text=True, check=True)
    found = re.search(r"I\s+refs:\s+([\d,]+)", proc.stderr)
    if found is None:
        raise RuntimeError(f"valgrind printed no instruction count:\n{proc.stderr[-500:]}")
    return int(found.group(1).replace(",", ""))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, help="another checkout (e.g. the previous commit) to count beside")
    args = parser.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("startup_instructions: valgrind is not installed; nothing counted", file=sys.stderr)
        return 2
    trees = ([("before", args.before.resolve())] if args.before else []) + [("this tree", TREE)]
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env.update(PYTHONPYCACHEPREFIX=str(Path(tmp) / "pycache"), PYTHONHASHSEED="0", OPENBLAS_NUM_THREADS="1")
        record = str(Path(tmp) / "rec.csv")
        subprocess.run([sys.executable, "-m", "shaketable", "generate", record, "--duration", "1", "--fs", "1000",
                        "--noise-rms", "0.01", "--seed", "1"], env=dict(env, PYTHONPATH=str(TREE / "src")),
                       check=True, capture_output=True)
        cases = {"python -c 'import numpy'": ["-c", "import numpy"],
                 "python -c 'import shaketable'": ["-c", "import shaketable"],
                 "shaketable estimate rec.csv --f0 5 --seed 1 (sa)": ["-m", "shaketable", "estimate", record,
                                                                      "--f0", "5", "--seed", "1"],
                 "... --method ls": ["-m", "shaketable", "estimate", record, "--f0", "5", "--method", "ls"]}
        rows = {name: [count(tree, argv, env) for _, tree in trees] for name, argv in cases.items()}
    head = ["fresh process"] + [f"{label} [M instr.]" for label, _ in trees] + (["after/before"] if args.before else [])
    print(" | ".join(head))
    for name, values in rows.items():
        cells = [name] + [f"{v / 1e6:.1f}" for v in values]
        if args.before:
            cells.append(f"{values[1] / values[0]:.3f}")
        print(" | ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
