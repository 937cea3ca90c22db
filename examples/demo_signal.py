"""Write a distorted shaking-table acceleration record for `make demo`.

The harmonic amplitudes are those the paper measured (Table 3) at a
4 sin(2 pi 5 t) m/s^2 excitation; the phases, offset and noise are ours.
Usage: python examples/demo_signal.py OUT.csv
"""

import sys
from pathlib import Path

import numpy as np

from shaketable import paper
from shaketable.signals import harmonic_signal

PHASES = (-0.12, 0.9, -2.1, 0.4, 2.6, -1.3)  # rad, chosen for the demo


def main(out: str) -> None:
    t, a = harmonic_signal(
        paper.TABLE3_AMPLITUDES, PHASES, f0=paper.TABLE3_F0, fs=1000.0, duration=2.0,
        offset=0.05, noise_rms=0.02, seed=2024,
    )
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([t, a]), delimiter=",", header="time,accel", comments="", fmt="%.6f")
    print(f"wrote {path}: {t.size} samples, 5 Hz fundamental, Table 3 harmonics, offset 0.05, noise 0.02 m/s^2 RMS")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python examples/demo_signal.py OUT.csv")
    main(sys.argv[1])
