"""Online trackers: the streaming protocol, references, and the bad-input rules."""

import inspect
import math

import numpy as np
import pytest

from shaketable import amplitude_phase_to_weights, estimate, paper, regressor
from shaketable.errors import InvalidParameterError, InvalidSignalError
from shaketable.signals import paper_signal
from shaketable.tracking import TRACKERS, convergence_time, total_vector_error, track, tracker, tracker_options

FS, F0 = 1000.0, 5.0
TRUTH = amplitude_phase_to_weights(paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES)


def _state(tr):
    return {k: v.copy() for k, v in vars(tr).items() if isinstance(v, np.ndarray)}


@pytest.mark.parametrize("method", sorted(TRACKERS))
def test_blocks_give_the_same_bits_as_single_samples(method):
    _, a = paper_signal(duration=0.4, snr_db=30, seed=2)
    opts = {"seed": 3} if method == "sa" else {}
    one = tracker(method, fs=FS, f0=F0, **opts)
    for sample in a:
        one.update(sample)
    blocks = tracker(method, fs=FS, f0=F0, **opts)
    for chunk in np.split(a, [1, 7, 50, 51, 233]):
        blocks.update(chunk)
    np.testing.assert_array_equal(one.weights, blocks.weights)
    assert one.n_samples == blocks.n_samples == a.size
    est = blocks.estimate
    assert est.method == method and est.n_samples == a.size and est.weights.shape == (12,)


@pytest.mark.parametrize("method", sorted(TRACKERS))
def test_block_with_nan_is_rejected_and_nothing_is_lost(method):
    _, a = paper_signal(duration=0.1)
    tr = tracker(method, fs=FS, f0=F0, **({"seed": 1} if method == "sa" else {}))
    tr.update(a[:50])
    before = _state(tr)
    bad = a[50:80].copy()
    bad[7] = math.nan
    with pytest.raises(InvalidSignalError, match="sample 7 of the block is nan"):
        tr.update(bad)
    after = _state(tr)
    assert tr.n_samples == 50
    for key in before:
        np.testing.assert_array_equal(before[key], after[key])


@pytest.mark.parametrize("method", sorted(TRACKERS))
def test_memory_does_not_grow(method):
    tr = tracker(method, fs=FS, f0=F0, **({"seed": 1} if method == "sa" else {}))
    _, a = paper_signal(duration=5.0)
    tr.update(a[:10])
    size = sum(v.nbytes for v in _state(tr).values())
    tr.update(a[10:])
    assert sum(v.nbytes for v in _state(tr).values()) == size


def test_rls_at_forgetting_one_is_regularised_batch_least_squares():
    t, a = paper_signal(duration=0.7, snr_db=20, seed=4)
    prior = 100.0
    tr = tracker("rls", fs=FS, f0=F0, forgetting=1.0, prior=prior, offset=True)
    tr.update(a)
    h = regressor(t, F0, 6, offset=True)
    # RLS from x = 0, P = prior I minimises sum e^2 + x'x / prior exactly.
    batch = np.linalg.solve(h.T @ h + np.eye(13) / prior, h.T @ a)
    np.testing.assert_allclose(tr._x, batch, rtol=0, atol=1e-9)
    # With a weak prior it is plain least squares.
    weak = tracker("rls", fs=FS, f0=F0, forgetting=1.0)
    weak.update(a)
    np.testing.assert_allclose(weak.weights, estimate(a, FS, f0=F0, method="ls").weights, rtol=0, atol=1e-8)


def test_rls_agrees_with_padasip_sample_by_sample():
    padasip = pytest.importorskip("padasip")
    t, a = paper_signal(duration=0.3, snr_db=30, seed=5)
    h = regressor(t, F0, 6)
    ours = track(a, FS, f0=F0, method="rls", offset=False, forgetting=0.99, prior=10.0)
    theirs = padasip.filters.FilterRLS(12, mu=0.99, eps=0.1, w="zeros")
    for k in range(a.size):
        theirs.adapt(a[k], h[k])
        np.testing.assert_allclose(ours.weights[k], theirs.w, rtol=1e-9, atol=1e-9)


def test_rls_covariance_stays_symmetric_positive_definite():
    _, a = paper_signal(duration=200.0, snr_db=40, seed=6)
    tr = tracker("rls", fs=FS, f0=F0, forgetting=0.999)
    tr.update(a)
    p = tr.covariance
    np.testing.assert_array_equal(p, p.T)
    eig = np.linalg.eigvalsh(p)
    assert eig.min() > 0 and np.isfinite(eig).all()
    # Steady state with forgetting lam: P ~ (1 - lam) (E[h h'])^-1, eigenvalues ~ 2e-3 and 1e-3.
    assert 1e-4 < eig.min() and eig.max() < 1e-2
    assert total_vector_error(tr.weights, TRUTH)[0] < 0.01


def test_kalman_without_process_noise_is_rls():
    _, a = paper_signal(duration=0.5, snr_db=30, seed=7)
    k = tracker("kalman", fs=FS, f0=F0, q=0.0, r=1.0, prior=1e4)
    r = tracker("rls", fs=FS, f0=F0, forgetting=1.0, prior=1e4)
    k.update(a)
    r.update(a)
    np.testing.assert_allclose(k.weights, r.weights, rtol=0, atol=1e-8)


def test_kalman_follows_drifting_amplitude():
    t = np.arange(20000) / FS
    amp = 4.0 + 0.1 * t  # slow drift: 2 m/s^2 over 20 s
    a = amp * np.sin(2 * np.pi * F0 * t)
    ref = np.column_stack([amp, np.zeros_like(amp)])
    drift = track(a, FS, f0=F0, method="kalman", harmonics=1, offset=False, q=1e-4, reference=ref)
    frozen = track(a, FS, f0=F0, method="rls", harmonics=1, offset=False, forgetting=1.0, reference=ref)
    assert drift.tve[-5000:].max() < 0.01 < frozen.tve[-5000:].max()


def test_nlms_converges_and_rejects_unstable_steps():
    _, a = paper_signal(duration=3.0)
    tr = track(a, FS, f0=F0, method="nlms", offset=False, reference=TRUTH)
    assert tr.tve[-1] < 0.01 and tr.tve[-1] < tr.tve[1000] / 3
    for mu in (0.0, 2.0, -1.0, 2.5):
        with pytest.raises(InvalidParameterError, match="mu"):
            tracker("nlms", fs=FS, f0=F0, mu=mu)


@pytest.mark.parametrize("proposal, within", [("whitened", 0.3), ("coordinate", 1.0)])
def test_sa_tracker_converges_through_accepted_moves(proposal, within):
    _, a = paper_signal(duration=1.5)
    tr = track(a, FS, f0=F0, method="sa", offset=False, reference=TRUTH, proposal=proposal, seed=0)
    assert tr.convergence_time is not None and tr.convergence_time < within
    sa = tracker("sa", fs=FS, f0=F0, offset=False, proposal=proposal, seed=0)
    sa.update(a)
    moves, accepted = sa.moves_made
    assert moves >= a.size * sa.moves and 0 < accepted < moves
    again = tracker("sa", fs=FS, f0=F0, offset=False, proposal=proposal, seed=0)
    again.update(a)
    np.testing.assert_array_equal(sa.weights, again.weights)
    other = tracker("sa", fs=FS, f0=F0, offset=False, proposal=proposal, seed=1)
    other.update(a)
    assert not np.array_equal(sa.weights, other.weights)


@pytest.mark.parametrize("method, options, fields", [
    ("rls", {"forgetting": 0.99}, {"forgetting": 0.99}),
    ("nlms", {"mu": 0.25, "eps": 1e-3}, {"mu": 0.25, "eps": 1e-3}),
    ("kalman", {"q": 1e-4, "r": 0.5}, {"q": 0.5e-4, "r": 0.5}),  # the kernel's q is the variance q r
    ("sa", {"forgetting": 0.99, "theta": 0.2, "innovation_moves": 5, "moves": 7, "seed": 0},
     {"forgetting": 0.99, "theta": 0.2, "innovation_moves": 5, "moves": 7, "target": 0.3, "gain": 1.0,
      "rate_memory": 0.5}),
])
def test_the_kernels_settings_record_holds_the_options_by_name(method, options, fields):
    tr = tracker(method, fs=FS, f0=F0, harmonics=4, offset=False, **options)
    record = tr._settings[0]
    assert record["ratio"] == F0 / FS and record["harmonics"] == 4 and record["offset"] == 0
    assert record["beta"] == tr.statistics_memory
    for name in record.dtype.names:
        if name in fields:
            assert record[name] == pytest.approx(fields[name], rel=1e-15), name
        elif name not in ("ratio", "harmonics", "offset", "beta"):
            assert record[name] == 0, f"{method} sets {name}, which it does not use"


def test_sa_tracker_stays_on_the_optimum_under_noise():
    _, a = paper_signal(duration=3.0, snr_db=40, seed=8)
    sa = track(a, FS, f0=F0, method="sa", offset=False, reference=TRUTH, seed=0)
    rls = track(a, FS, f0=F0, method="rls", offset=False, reference=TRUTH, prior=1e10)
    # Both minimise the same exponentially weighted objective; SA's thermal spread is small.
    assert sa.tve[-1] < 0.01 and abs(sa.tve[-1] - rls.tve[-1]) < 0.005


def test_track_history_and_harmonics():
    t, a = paper_signal(duration=1.0)
    tr = track(a, FS, f0=F0, method="rls", offset=False)
    assert tr.weights.shape == (1000, 12) and tr.amplitudes.shape == (1000, 6) and tr.error.shape == (1000,)
    # The per-harmonic extraction adds up to the model with the evolving weights.
    total = sum(tr.harmonic(n) for n in range(1, 7))
    np.testing.assert_allclose(total[-1], a[-1], atol=1e-9)
    np.testing.assert_allclose(tr.reference, estimate(a, FS, f0=F0, method="ls", offset=False).weights)
    d = tr.to_dict()
    assert {"method", "convergence_time", "final"} <= set(d) and "per_sample_us" not in d
    assert d["final"]["method"] == "rls" and d["n_samples"] == 1000


def test_convergence_time_definition():
    t = np.arange(10) * 0.1
    ref = np.array([1.0, 0.0])
    w = np.column_stack([np.array([2, 1.5, 1.0, 1.005, 1.02, 1.0, 1.0, 1.0, 1.0, 1.0]), np.zeros(10)])
    assert convergence_time(t, w, ref) == pytest.approx(0.5)  # after the last excursion at 0.4 s
    assert convergence_time(t, w, ref, after=0.7) == pytest.approx(0.7)
    w[-1, 0] = 2.0
    assert convergence_time(t, w, ref) is None
    with pytest.raises(InvalidParameterError, match="zero"):
        total_vector_error(w, np.zeros(2))


def test_convergence_after_a_step():
    t = np.arange(2000) / FS
    amps = np.array(paper.TABLE2_AMPLITUDES)
    stepped = amps.copy()
    stepped[4] *= 1.5
    w1 = amplitude_phase_to_weights(amps, paper.TABLE2_PHASES)
    w2 = amplitude_phase_to_weights(stepped, paper.TABLE2_PHASES)
    from shaketable.harmonics import synthesize

    a = np.where(t < 1.0, synthesize(t, w1, F0), synthesize(t, w2, F0))
    ref = np.where((t < 1.0)[:, None], w1, w2)
    tr = track(a, FS, f0=F0, method="rls", offset=False, reference=ref, forgetting=0.98)
    assert 0 < tr.convergence_after(1.0) < 0.2


@pytest.mark.parametrize(
    "method, options, match",
    [
        ("rls", {"forgetting": 0.0}, "forgetting"),
        ("rls", {"forgetting": 1.5}, r"\(0, 1\]"),
        ("sa", {"forgetting": math.nan}, "forgetting"),
        ("sa", {"proposal": "random"}, "proposal"),
        ("rls", {"bogus": 1}, "bogus"),
        ("magic", {}, "not a tracker"),
    ],
)
def test_bad_tracker_options(method, options, match):
    with pytest.raises(InvalidParameterError, match=match):
        tracker(method, fs=FS, f0=F0, **options)


@pytest.mark.parametrize("method", sorted(TRACKERS))
def test_every_declared_option_is_taken_and_an_unknown_one_named(method):
    # The options are the class's keyword parameters: each one given its default builds the same tracker.
    cls = TRACKERS[method]
    signature = inspect.signature(cls).parameters
    defaults = {name: p.default for name, p in signature.items() if name in tracker_options(cls)}
    assert set(defaults) == set(tracker_options(cls)) and "offset" in defaults
    assert isinstance(tracker(method, fs=FS, f0=F0, **defaults), cls)
    with pytest.raises(InvalidParameterError, match=r"no option 'bogus'; its options are offset, ") as err:
        tracker(method, fs=FS, f0=F0, bogus=1)
    assert all(name in str(err.value) for name in tracker_options(cls))


def test_track_refuses_an_unknown_option_before_any_work(monkeypatch):
    import shaketable.tracking.history as history

    def no_estimate(*args, **kwargs):
        raise AssertionError("the batch estimate ran before the options were checked")

    monkeypatch.setattr(history, "estimate", no_estimate)
    with pytest.raises(InvalidParameterError, match="tracker 'nlms' has no option 'forgetting'"):
        track(np.ones(100), FS, f0=F0, method="nlms", forgetting=0.99)


def test_harmonics_above_nyquist():
    with pytest.raises(InvalidParameterError, match="Nyquist"):
        tracker("rls", fs=FS, f0=100.0, harmonics=6)


def test_divergence_is_refused_and_the_state_restored():
    _, a = paper_signal(duration=0.5, snr_db=40, seed=1)
    tr = tracker("kalman", fs=FS, f0=F0, q=1e300)
    before = _state(tr)
    with pytest.raises(InvalidSignalError, match="diverged"):
        tr.update(a)
    for key, value in before.items():
        np.testing.assert_array_equal(value, _state(tr)[key])
    assert tr.n_samples == 0


def test_nan_tve_is_not_convergence():
    t = np.arange(3) * 0.1
    w = np.array([[1.0, 0.0], [np.nan, 0.0], [np.nan, 0.0]])
    assert convergence_time(t, w, np.array([1.0, 0.0])) is None


def test_silent_record_has_no_convergence_time():
    tr = track(np.zeros(300), FS, f0=F0, method="rls")
    assert tr.convergence_time is None and tr.to_dict()["convergence_time"] is None


@pytest.mark.parametrize("bad, match", [(1e200, "within"), (True, "cannot be tracked"), (None, "cannot be tracked"),
                                        (np.array([1 + 2j]), "dtype")])
def test_bad_samples(bad, match):
    tr = tracker("rls", fs=FS, f0=F0)
    with pytest.raises(InvalidSignalError, match=match):
        tr.update(bad)
    assert tr.estimate.n_samples == 0


def test_tracker_limits():
    with pytest.raises(InvalidParameterError, match="harmonics"):
        tracker("rls", fs=1e9, f0=1.0, harmonics=100_000)
    with pytest.raises(InvalidParameterError, match="prior"):
        tracker("sa", fs=FS, f0=F0, prior=1e300)


def test_the_trackers_harmonics_check_costs_an_fft_at_any_sampling_rate():
    # 20 kHz, 5 Hz: 1,960 harmonics below Nyquist; the check must not build (or refuse) a model of all of them.
    from shaketable.diagnostics import WarningCode, codes
    from shaketable.tracking import track

    fs = 20000.0
    t = np.arange(40000) / fs
    x = 4 * np.sin(2 * np.pi * 5 * t) + 0.5 * np.sign(np.sin(2 * np.pi * 5 * t))  # a square wave's odd lines
    tr = track(x, fs, f0=5.0, method="rls")
    assert WarningCode.HARMONICS_BEYOND_N in codes(tr.warnings)
