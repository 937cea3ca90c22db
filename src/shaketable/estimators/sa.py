"""``sa``: the paper's simulated annealing (section 3), taken to the exact optimum.

Metropolis acceptance, an initial temperature at which nearly every move is
accepted, geometric cooling ``T <- alpha T`` and a fixed number of neighbour
solutions per temperature, minimising eq. (11). Two choices make it reach the
least-squares optimum instead of stopping near 1e-3: eq. (11) is evaluated as a
quadratic form built once (a move costs O(1), not O(samples)), and each
coordinate's step size adapts to its acceptance rate, so the chain closes in on
the optimum geometrically. See ``docs/paper-notes.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InvalidParameterError
from ._base import Fit, Problem

_NO_TRACE = np.empty((0, 2))
_KERNELS = "shaketable._kernels.annealing"
# Moves a process anneals interpreted (``_kernels/_jit.py``: the same kernel without numba), in all,
# before it loads the compiled kernel: numba's import, registries and cache cost about 0.9 s in a fresh
# process; an interpreted move costs about 10 us with 6 harmonics (a problem of about 5000 moves, 50 ms),
# 14 us with 10 (110 ms), more with more unknowns: a problem of more than INTERPRETED_UNKNOWNS (11
# harmonics, offset and trend) runs compiled from the start. A process that estimates a few small
# records never loads numba; one that estimates many pays at most this budget (about 0.2 s) on top of
# the load. A run the budget cuts short is run again compiled from its start (the same chain: same
# seed, same arithmetic), so the result never depends on the path.
INTERPRETED_MOVES = 20_000
INTERPRETED_UNKNOWNS = 24
_interpreted_moves = 0


@dataclass(frozen=True)
class AnnealingInfo:
    """What one annealing run did."""

    stages: int
    moves: int
    accepted: int
    initial_temperature: float
    first_stage_acceptance: float
    converged: bool


@dataclass(frozen=True)
class SimulatedAnnealing:
    """Simulated annealing on eq. (11).

    Parameters
    ----------
    alpha : float
        Cooling factor, ``T <- alpha T`` after each temperature stage, in (0, 1).
    sweeps : int
        Neighbour solutions per temperature, in passes over the ``m`` coordinates
        (``sweeps * m`` moves per stage).
    initial_acceptance : float
        Probability with which the mean uphill trial move is accepted at ``T0``.
    target_acceptance : float
        Acceptance rate the per-coordinate step sizes steer towards.
    step_gain : float
        Gain of the step adaptation, ``s_i <- s_i exp(step_gain (rate - target_acceptance))``.
    xtol : float
        Relative tolerance on the weights at which the chain stops.
    max_moves : int
        Budget of neighbour evaluations; the result warns when it runs out.
    start : {"zero", "random"}
        Start from the zero vector or from a seeded random point.
    """

    alpha: float = 0.3
    sweeps: int = 3
    initial_acceptance: float = 0.95
    target_acceptance: float = 0.3
    step_gain: float = 1.5
    xtol: float = 1e-13
    max_moves: int = 20_000_000
    start: str = "zero"
    name: str = "sa"
    stochastic: bool = True

    def __post_init__(self):
        for name in ("alpha", "initial_acceptance", "target_acceptance"):
            value = _validate.positive_float(getattr(self, name), name)
            if value >= 1.0:
                raise InvalidParameterError(f"{name}={value} is out of range; it must be in (0, 1)")
        _validate.positive_float(self.step_gain, "step_gain")
        _validate.positive_float(self.xtol, "xtol")
        _validate.integer(self.sweeps, "sweeps", minimum=1)
        _validate.integer(self.max_moves, "max_moves", minimum=1)
        if self.start not in ("zero", "random"):
            raise InvalidParameterError(f"start={self.start!r} is not known; use 'zero' or 'random'")

    def anneal(self, gram, b, c, seed: int, *, x0=None, trace=None):
        """Run the kernel on a prebuilt quadratic form; returns ``(x, AnnealingInfo, n_trace)``."""
        gram = np.ascontiguousarray(gram, dtype=np.float64)
        b = np.ascontiguousarray(b, dtype=np.float64)
        if x0 is None:
            x0 = np.zeros(b.size)
            if self.start == "random":
                # A seeded random point at the scale of the weights, |x_i| ~ sqrt(c / G_ii).
                scale = np.sqrt(max(c, 0.0) / np.maximum(np.diag(gram), 1e-300))
                x0 = np.random.default_rng(seed).uniform(-1.0, 1.0, b.size) * scale
        x0 = np.ascontiguousarray(x0, dtype=np.float64)
        trace = _NO_TRACE if trace is None else trace
        args = (gram, b, float(c), x0, np.uint64(seed), float(self.alpha), int(self.sweeps),
                float(self.initial_acceptance), float(self.target_acceptance), float(self.step_gain),
                float(self.xtol))
        out = _interpreted(args, int(self.max_moves), trace)
        if out is None:
            from .._kernels import annealing  # numba is loaded on first use only

            out = annealing.anneal(*args, int(self.max_moves), trace)
        x, stages, moves, accepted, t0, first, converged, n_trace = out
        info = AnnealingInfo(int(stages), int(moves), int(accepted), float(t0), float(first), bool(converged))
        return x, info, int(n_trace)

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        seed = _validate.seed_value(seed)
        # Centre (when an offset is estimated) and scale the record first, so the
        # quadratic form neither cancels on a large offset nor over/underflows; the
        # weights scale back exactly and the offset takes the mean back.
        mean = problem.signal_mean if problem.offset else 0.0
        scale = float(np.max(np.abs(problem.signal - mean))) if not problem.large else \
            float(max(abs(problem.signal_range[1] - mean), abs(problem.signal_range[0] - mean)))
        if scale == 0.0:
            return Fit(weights=np.zeros(2 * problem.harmonics), offset=mean, trend=0.0)
        # eq. (11) as a quadratic form, built once: f(x) = a'a - 2 b'x + x'Gx.
        if problem.large:  # in one compiled pass, without the regressor
            gram, b, c = problem.centred(mean)
            b, c = b / scale, c / scale**2
        else:
            a = (problem.signal - mean) / scale
            h = problem.design
            gram, b, c = problem.gram, h.T @ a, float(a @ a)
        x, info, _ = self.anneal(gram, b, c, seed)
        x = x * scale
        warnings = ()
        if not info.converged:
            warnings = (Diagnostic(
                WarningCode.NOT_CONVERGED,
                f"simulated annealing stopped after its budget of {info.moves} moves without "
                f"converging (record of {problem.cycles:.3g} periods); the weights may be inexact"),
            )
        weights, offset, trend = problem.split(x)
        return Fit(weights=weights, offset=offset + mean, trend=trend, warnings=warnings)


def _compiled_loaded() -> bool:
    """Whether this process has imported the compiled kernels (and so numba) already."""
    import sys

    return _KERNELS in sys.modules


def _interpreted(args, max_moves: int, trace):
    """The annealing kernel's result, run interpreted, while the process's budget of interpreted moves
    lasts and the compiled kernel is not loaded yet; None when it is to run compiled."""
    global _interpreted_moves

    budget = INTERPRETED_MOVES - _interpreted_moves
    if budget <= 0 or args[1].size > INTERPRETED_UNKNOWNS or _compiled_loaded():
        return None
    from .._kernels._jit import interpreted

    limit = min(max_moves, budget)
    with np.errstate(over="ignore"):  # the generator's uint64 arithmetic wraps, as compiled
        out = interpreted(_KERNELS).anneal(*args, limit, trace)
    _interpreted_moves += int(out[2])
    converged = bool(out[6])
    return out if converged or limit == max_moves else None
