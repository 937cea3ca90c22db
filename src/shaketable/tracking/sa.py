"""``sa``: the paper's simulated annealing, online.

Plainly: the default (``proposal="whitened"``) moves are preconditioned by the RLS
covariance's square root (Potter's S), their length is scaled by the whitened gradient's
norm, and its innovation moves follow the RLS gain direction, so it converges like RLS
with annealing noise on top (1 % TVE on the paper's signal in 0.062 s noiseless, 0.149 s
at 40 dB; ``rls`` 0.045 s and 0.150 s); the paper-faithful form, moves in the weight
coordinates (``proposal="coordinate"``), needs 0.181 s and 0.187 s
(benchmarks/bench_tracking.py).

After every sample the objective J_k(x) = sum_i forgetting^(k-i) (a_i - h_i'x)^2,
plus the same prior as ``rls``, is brought up to date recursively and annealed for a
fixed budget of neighbour evaluations, warm-started from the previous estimate.
Exponential forgetting (not a sliding window) keeps the update O(m^2) per sample with
no sample buffer. The default whitened proposals keep J through a square root of G^-1
and exact recursions for the whitened gradient and the energy (never forming G); the
coordinate proposals keep the quadratic form c - 2 b'x + x'Gx itself. The annealer is
validated up to about a dozen harmonics; with many more (40) on a short record it does
not converge where rls does.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate
from ..errors import InvalidParameterError
from ._base import Tracker, forgetting_factor


class SATracker(Tracker):
    """Simulated annealing on the exponentially weighted objective, a fixed budget per sample.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    f0 : float
        The fundamental [Hz] (known).
    harmonics : int
        Harmonics tracked, N (all below Nyquist).
    offset : bool
        Whether an offset is tracked too (the last weight).
    forgetting : float
        Forgetting factor in (0, 1].
    prior : float
        Prior covariance, as for ``rls``: J includes forgetting^k x'x / prior.
    moves : int or None
        Coordinate neighbour evaluations per sample; default ``2 m`` (two passes).
    proposal : {"whitened", "coordinate"}
        ``"coordinate"`` moves one weight at a time and keeps G explicitly, as the batch
        annealer; ``"whitened"`` (default) moves along the columns of a square root S of
        G^-1, kept by the Potter update, where the energy is isotropic and its change
        is exact without forming G, which is too ill-conditioned in the first
        fraction of a period for weight-coordinate moves to keep up.
    innovation_moves : int
        Whitened only: extra neighbour evaluations per sample along the direction in
        which the new sample moved the optimum.
    theta : float
        Temperature as a fraction of the estimated noise variance J_min / (n_eff - m).
    target_acceptance, step_gain, rate_memory : float
        Step adaptation: towards this acceptance rate, with this gain, on acceptance rates
        averaged with this memory.
    seed : None, int or numpy.random.Generator
        The same seed gives the same bits.
    """

    name = "sa"
    stochastic = True

    def __init__(self, *, fs: float, f0: float, harmonics: int = 6, offset: bool = True, forgetting: float = 0.999,
                 prior: float = 1e11, moves: int | None = None, proposal: str = "whitened", innovation_moves: int = 32,
                 theta: float = 0.1, target_acceptance: float = 0.3, step_gain: float = 1.0, rate_memory: float = 0.5,
                 seed: int | np.random.Generator | None = None) -> None:
        super().__init__(fs=fs, f0=f0, harmonics=harmonics, offset=offset)
        from .._kernels.primitives import rng_state

        self.forgetting = forgetting_factor(forgetting)
        self.prior = _validate.positive_float(prior, "prior")
        if self.prior > 1e20:
            raise InvalidParameterError(f"prior={prior:g} is out of range; it must be in (0, 1e20]")
        self.moves = 2 * self.unknowns if moves is None else _validate.integer(moves, "moves", minimum=0)
        if proposal not in ("whitened", "coordinate"):
            raise InvalidParameterError(f"proposal={proposal!r} is not known; use 'whitened' or 'coordinate'")
        self.proposal = proposal
        self.innovation_moves = _validate.integer(innovation_moves, "innovation_moves", minimum=0)
        self.theta = _validate.positive_float(theta, "theta")
        self.target_acceptance = _validate.positive_float(target_acceptance, "target_acceptance")
        if self.target_acceptance >= 1:
            raise InvalidParameterError(f"target_acceptance={target_acceptance} must be in (0, 1)")
        self.step_gain = _validate.positive_float(step_gain, "step_gain")
        self.rate_memory = float(rate_memory)
        if not 0.0 <= self.rate_memory < 1.0:
            raise InvalidParameterError(f"rate_memory={rate_memory} must be in [0, 1)")
        self.seed = _validate.seed_value(seed)
        m = self.unknowns
        if proposal == "whitened":
            self._S = np.eye(m) * math.sqrt(self.prior)  # S S' = G^-1; G starts at the prior I / prior
            self._r = np.zeros(m)  # whitened gradient S'(G x - b); zero at x = 0 with b = 0
        else:
            self._G = np.eye(m) / self.prior
            self._b = np.zeros(m)
        self._state = np.zeros(3)  # (J or c, n_eff, recent mean squared prediction error)
        # Step factors on the length scale sqrt(|r|^2 / m + T), adapted per coordinate.
        self._steps = np.ones(m + 1)  # the last one is for the innovation moves
        self._rates = np.full(m + 1, self.target_acceptance)
        self._rng = rng_state(np.uint64(self.seed))
        self._counters = np.zeros(2, dtype=np.int64)
        self._settings = self._kernel_settings(
            forgetting=self.forgetting, moves=self.moves, innovation_moves=self.innovation_moves, theta=self.theta,
            target=self.target_acceptance, gain=self.step_gain, rate_memory=self.rate_memory)

    @property
    def statistics_memory(self) -> float:
        """Factor of the running RMS values: the forgetting factor."""
        return self.forgetting

    @property
    def moves_made(self) -> tuple[int, int]:
        """(neighbour evaluations, accepted moves) so far."""
        return int(self._counters[0]), int(self._counters[1])

    def _run(self, block: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
        from .._kernels import trackers

        common = {"samples": block, "k0": self._k, "settings": self._settings, "x": self._x, "state": self._state,
                  "steps": self._steps, "rates": self._rates, "rng": self._rng, "stats": self._stats,
                  "counters": self._counters, "history": history, "errors": errors}
        if self.proposal == "whitened":
            trackers.sa_whitened(S=self._S, r=self._r, **common)
        else:
            trackers.sa_coordinate(G=self._G, b=self._b, **common)
