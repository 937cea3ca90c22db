"""Reference data printed in the paper (Yao, Wan and Fu), as published.

Section 5 / Table 2: the six-harmonic simulation signal and the paper's estimates.
Section 6 / Table 3: the harmonic amplitudes measured at the 4 sin(2 pi 5 t) m/s^2
excitation and their THD.
"""

from __future__ import annotations

# Section 5: a(t) = 10 sin(10 pi t) + 8 sin(20 pi t - 1.2) + 6 sin(30 pi t + 0.55)
#                 + 4 sin(40 pi t - 0.8) + 2 sin(50 pi t + 1.4) + 1 sin(60 pi t + 1)
TABLE2_F0 = 5.0  # Hz
TABLE2_AMPLITUDES = (10.0, 8.0, 6.0, 4.0, 2.0, 1.0)  # m/s^2
TABLE2_PHASES = (0.0, -1.2, 0.55, -0.8, 1.4, 1.0)  # rad
# The paper does not state its sampling; shaketable samples at 1 kHz for 1 s
# (docs/paper-notes.md).
TABLE2_FS = 1000.0  # Hz
TABLE2_DURATION = 1.0  # s
# Table 2, "Estimated Value" columns, as printed.
TABLE2_PAPER_AMPLITUDES = (9.999816, 8.000417, 5.999853, 4.000689, 1.999284, 0.999776)
TABLE2_PAPER_PHASES = (-0.000004, -1.19999, 0.550035, -0.79981, 1.399997, 0.999728)

# Section 6: excitation 4 sin(2 pi 5 t) m/s^2; Table 3 amplitudes A1..A6 and THD.
TABLE3_F0 = 5.0  # Hz
TABLE3_EXCITATION_AMPLITUDE = 4.0  # m/s^2
TABLE3_AMPLITUDES = (3.9830, 0.4162, 0.3510, 0.1971, 0.5824, 0.3306)  # m/s^2
TABLE3_THD = 0.2222  # eq. (14), printed as 22.22 %
