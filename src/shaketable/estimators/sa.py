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

import functools
import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .. import _validate
from .._kernels import _jit
from .._kernels.layout import ANNEALING, AnnealOutcome, Stop, record
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InvalidParameterError
from ._base import Fit, Problem

if TYPE_CHECKING:
    from numpy.typing import NDArray

_NO_TRACE = np.empty((0, 2))
_KERNELS = "shaketable._kernels.annealing"
_PRIMITIVES = "shaketable._kernels.primitives"
# The random start's stream: the seed's bits flipped, so it is not the chain's own stream.
_START_STREAM = 0xFFFF_FFFF_FFFF_FFFF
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
    """What one annealing run did.

    Attributes
    ----------
    stages : int
        Temperature stages run.
    moves : int
        Neighbour evaluations.
    accepted : int
        Accepted moves.
    initial_temperature : float
        T0.
    first_stage_acceptance : float
        Acceptance rate of the first stage.
    stop : Stop
        ``Stop.CONVERGED``, or ``Stop.BUDGET_EXHAUSTED`` when ``max_moves`` ran out first.
    """

    stages: int
    moves: int
    accepted: int
    initial_temperature: float
    first_stage_acceptance: float
    stop: Stop

    @property
    def converged(self) -> bool:
        """Whether the chain met its tolerance before the budget ran out."""
        return self.stop is Stop.CONVERGED


class Annealed(NamedTuple):
    """What :meth:`SimulatedAnnealing.anneal` gives back (unpacks as ``x, info, n_trace``).

    Parameters
    ----------
    x : numpy.ndarray
        The final weights.
    info : AnnealingInfo
        What the run did.
    n_trace : int
        Accepted moves written to the trace.
    """

    x: NDArray[np.float64]
    info: AnnealingInfo
    n_trace: int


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
        Start from the zero vector or from a seeded random point (drawn from the kernels'
        xoshiro256** generator, on a stream apart from the chain's).
    name : str
        The registry's name of the method.
    stochastic : bool
        Whether the result depends on the seed (it does, in its last bits).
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
    _record: np.ndarray = field(init=False, repr=False, compare=False)  # the kernel's settings, set once

    def __post_init__(self) -> None:
        for name in ("alpha", "initial_acceptance", "target_acceptance"):
            value = _validate.positive_float(getattr(self, name), name)
            if value >= 1.0:
                raise InvalidParameterError(f"{name}={value} is out of range; it must be in (0, 1)")
        _validate.positive_float(self.step_gain, "step_gain")
        _validate.positive_float(self.xtol, "xtol")
        _validate.integer(self.sweeps, "sweeps", minimum=1)
        _validate.integer(self.max_moves, "max_moves", minimum=1)
        # The kernel's settings record, built once per annealer (building one costs a tenth of a small run).
        object.__setattr__(self, "_record", _settings_record(
            float(self.alpha), int(self.sweeps), float(self.initial_acceptance), float(self.target_acceptance),
            float(self.step_gain), float(self.xtol), int(self.max_moves)))
        if self.start not in ("zero", "random"):
            raise InvalidParameterError(f"start={self.start!r} is not known; use 'zero' or 'random'")

    def anneal(self, gram: NDArray[np.float64], b: NDArray[np.float64], c: float, seed: int, *,
               x0: NDArray[np.float64] | None = None, trace: NDArray[np.float64] | None = None) -> Annealed:
        """Run the kernel on a prebuilt quadratic form f(x) = c - 2 b'x + x'Gx.

        Parameters
        ----------
        gram : numpy.ndarray
            G = H'H, shape (m, m).
        b : numpy.ndarray
            H'a, shape (m,).
        c : float
            a'a.
        seed : int
            Seed of the chain (and of the random start).
        x0 : numpy.ndarray, optional
            Starting point; default by ``start``.
        trace : numpy.ndarray, optional
            Shape (K, 2): receives (coordinate, step) of the first K accepted moves.

        Returns
        -------
        Annealed
            The final weights, what the run did, and how many moves the trace holds.
        """
        gram = np.ascontiguousarray(gram, dtype=np.float64)
        b = np.ascontiguousarray(b, dtype=np.float64)
        if x0 is None:
            x0 = np.zeros(b.size)
            if self.start == "random":
                x0 = _random_start(gram, b, c, seed)
        x0 = np.ascontiguousarray(x0, dtype=np.float64)
        inputs: dict[str, Any] = {"gram": gram, "b": b, "c": float(c), "x0": x0, "seed": seed,
                  "trace": _NO_TRACE if trace is None else trace}
        out = _interpreted(self, inputs)
        if out is None:
            from .._kernels import annealing  # numba is loaded on first use only

            out = annealing.anneal(settings=self._settings(self.max_moves), **inputs)
        info = AnnealingInfo(int(out.stages), int(out.moves), int(out.accepted), float(out.initial_temperature),
                             float(out.first_acceptance), out.stop)
        return Annealed(out.x, info, out.n_trace)

    def _settings(self, max_moves: int) -> NDArray[np.void]:
        """The kernel's :data:`~shaketable._kernels.layout.ANNEALING` record, with a budget of ``max_moves``."""
        if max_moves == self.max_moves:
            return self._record
        return _settings_record(float(self.alpha), int(self.sweeps), float(self.initial_acceptance),
                                float(self.target_acceptance), float(self.step_gain), float(self.xtol), max_moves)

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        """Anneal eq. (11) on ``problem`` to its least-squares optimum.

        Parameters
        ----------
        problem : Problem
            The record and the model.
        seed : int, optional
            The chain's seed (the same seed gives the same bits).

        Returns
        -------
        Fit
            Weights, offset and trend; warns ``NOT_CONVERGED`` when the budget ran out.
        """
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
        warnings: tuple[Diagnostic, ...] = ()
        if not info.converged:
            warnings = (Diagnostic(
                WarningCode.NOT_CONVERGED,
                f"simulated annealing stopped after its budget of {info.moves} moves without "
                f"converging (record of {problem.cycles:.3g} periods); the weights may be inexact"),
            )
        weights, offset, trend = problem.split(x)
        return Fit(weights=weights, offset=offset + mean, trend=trend, warnings=warnings)


@functools.lru_cache(maxsize=64)
def _settings_record(alpha: float, sweeps: int, initial_acceptance: float, target: float, gain: float, xtol: float,
                     max_moves: int) -> NDArray[np.void]:
    """The ANNEALING record of these settings, built once: building one costs about a tenth of a small run.

    The kernel only reads it (it is not made read-only: numba dispatches a read-only array about 8 us slower).
    """
    return record(ANNEALING, alpha=alpha, sweeps=sweeps, initial_acceptance=initial_acceptance, target=target,
                  gain=gain, xtol=xtol, max_moves=max_moves)


def _random_start(gram: NDArray[np.float64], b: NDArray[np.float64], c: float, seed: int) -> NDArray[np.float64]:
    """A seeded random point at the scale of the weights, |x_i| ~ sqrt(c / G_ii), from the kernels' generator."""
    primitives = _jit.interpreted(_PRIMITIVES)
    with np.errstate(over="ignore"):  # the generator's uint64 arithmetic wraps, as compiled
        state = primitives.rng_state(np.uint64(int(seed) ^ _START_STREAM))
        u = np.array([primitives.rng_uniform(state) for _ in range(b.size)])
    scale = np.sqrt(max(c, 0.0) / np.maximum(np.diag(gram), 1e-300))
    return (2.0 * u - 1.0) * scale


def _compiled_loaded() -> bool:
    """Whether this process has imported the compiled kernels (and so numba) already."""
    return _KERNELS in sys.modules


def _interpreted(sa: SimulatedAnnealing, inputs: dict[str, Any]) -> AnnealOutcome | None:
    """The annealing kernel's result, run interpreted; None when it is to run compiled.

    Interpreted while the process's budget of interpreted moves lasts and the compiled kernel
    is not loaded yet.
    """
    global _interpreted_moves

    budget = INTERPRETED_MOVES - _interpreted_moves
    if budget <= 0 or inputs["b"].size > INTERPRETED_UNKNOWNS or _compiled_loaded():
        return None
    twin = _jit.interpreted(_KERNELS)
    limit = min(int(sa.max_moves), budget)
    with np.errstate(over="ignore"):  # the generator's uint64 arithmetic wraps, as compiled
        out = twin.anneal(settings=sa._settings(limit), **inputs)
    _interpreted_moves += out.moves
    return out if out.stop is Stop.CONVERGED or limit == sa.max_moves else None
