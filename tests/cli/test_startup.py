"""A fresh process that estimates a small record loads only what it needs (issue 16: start-up).

The small-record path reads a plain CSV without pandas and anneals interpreted, without numba;
each shortcut must give the very bits of the path it replaces. No test here measures time
(benchmarks/bench_startup.py does).
"""

import io
import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shaketable import regressor
from shaketable._kernels import _jit
from shaketable._kernels.layout import AnnealOutcome, Stop
from shaketable.estimators import SimulatedAnnealing
from shaketable.estimators import sa as sa_module
from shaketable.io import _tabletext, csvfile

KERNELS = "shaketable._kernels.annealing"
PRIMITIVES = "shaketable._kernels.primitives"
# What a small `shaketable estimate` must not import (each costs from 0.05 to 0.5 s to load).
HEAVY = ("pandas", "scipy", "numba", "llvmlite", "matplotlib", "pyarrow", "h5py", "nptdms", "distributed", "dask",
         "pyuff", "lvm_read")
HEAVY_NUMPY = ("numpy.ma", "numpy.random")  # 15-20 ms each (np.median's NaN check, SeedSequence)


def _quadratic(harmonics, seed, n=600, fs=1000.0, f0=5.0, noise=0.05):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    h = regressor(t, f0, harmonics, offset=True)
    a = h @ rng.normal(size=h.shape[1]) + noise * rng.normal(size=n)
    return h.T @ h, h.T @ a, float(a @ a)


def _inputs(gram, b, c, seed, x0=None, trace=None):
    x0 = np.zeros(b.size) if x0 is None else x0
    return {"gram": np.ascontiguousarray(gram), "b": b, "c": c, "x0": x0, "seed": seed,
            "trace": np.empty((0, 2)) if trace is None else trace}


def _same_run(interpreted, compiled):
    """Every output of the kernel, the same bits."""
    assert interpreted.x.tobytes() == compiled.x.tobytes()
    assert interpreted._replace(x=None) == compiled._replace(x=None)


@pytest.mark.parametrize("harmonics, seed, start, max_moves", [
    (1, 0, "zero", 20_000_000), (6, 1, "zero", 20_000_000), (6, 2, "random", 20_000_000), (11, 3, "zero", 20_000_000),
    (3, 4, "random", 20_000_000), (20, 6, "zero", 20_000_000),
    (6, 5, "zero", 700),  # cut short by the budget: not converged, the same partial chain
])
def test_the_interpreted_kernel_gives_the_compiled_bits(harmonics, seed, start, max_moves):
    from shaketable._kernels import annealing

    gram, b, c = _quadratic(harmonics, seed)
    x0 = None if start == "zero" else np.random.default_rng(seed).uniform(-1, 1, b.size)
    trace_i, trace_c = np.zeros((500, 2)), np.zeros((500, 2))
    twin = _jit.interpreted(KERNELS)
    settings = SimulatedAnnealing()._settings(max_moves)
    with np.errstate(over="ignore"):
        interpreted = twin.anneal(settings=settings, **_inputs(gram, b, c, seed, x0, trace_i))
    compiled = annealing.anneal(settings=settings, **_inputs(gram, b, c, seed, x0, trace_c))
    _same_run(interpreted, compiled)
    assert trace_i.tobytes() == trace_c.tobytes()
    assert compiled.stop is (Stop.CONVERGED if max_moves > 1000 else Stop.BUDGET_EXHAUSTED)


def test_the_interpreted_generator_is_the_compiled_stream():
    from shaketable._kernels import primitives

    twin = _jit.interpreted(PRIMITIVES)
    for seed in (0, 1, 2**63 + 12345, 2**64 - 1):
        with np.errstate(over="ignore"):  # uint64 arithmetic wraps, as compiled
            s_i = twin.rng_state(np.uint64(seed))
            s_c = primitives.rng_state(np.uint64(seed))
            assert s_i.tobytes() == s_c.tobytes()
            drawn = [twin.rng_uniform(s_i) for _ in range(300)]
        assert drawn == [primitives.rng_uniform(s_c) for _ in range(300)]


def test_the_interpreted_module_is_the_kernel_source_without_numba():
    twin = _jit.interpreted(KERNELS)
    assert twin is _jit.interpreted(KERNELS)  # executed once
    assert twin.__file__ == __import__(KERNELS, fromlist=["_"]).__file__  # one definition, not a copy
    assert type(twin._anneal) is type(_quadratic)  # a plain function
    assert KERNELS + _jit._TWIN not in sys.modules


def test_the_twins_primitives_are_the_primitives_twin():
    """The annealing twin's ``from .primitives import ...`` gives the interpreted primitives, not numba's."""
    twin, primitives = _jit.interpreted(KERNELS), _jit.interpreted(PRIMITIVES)
    for name in ("rng_state", "rng_uniform", "metropolis", "adapt_step", "initial_temperature", "cool", "stopping"):
        assert getattr(twin, name) is getattr(primitives, name)
        assert type(getattr(primitives, name)) is type(_quadratic)
    assert twin.AnnealOutcome is AnnealOutcome and twin.Stop is Stop  # layout is shared as it is
    assert PRIMITIVES + _jit._TWIN not in sys.modules


def test_the_stop_codes_are_the_kernels():
    from shaketable._kernels import primitives

    assert [Stop.RUNNING, Stop.CONVERGED, Stop.BUDGET_EXHAUSTED] == [
        primitives.RUNNING, primitives.CONVERGED, primitives.BUDGET_EXHAUSTED]
    assert primitives.stopping(True, 10, 5) == Stop.CONVERGED  # a converged chain counts as converged at its budget
    assert primitives.stopping(False, 5, 5) == Stop.BUDGET_EXHAUSTED
    assert primitives.stopping(False, 4, 5) == Stop.RUNNING


@pytest.fixture
def fresh_process(monkeypatch):
    """The estimator as in a process that has loaded no compiled kernel and spent no interpreted moves."""
    monkeypatch.setattr(sa_module, "_compiled_loaded", lambda: False)
    monkeypatch.setattr(sa_module, "_interpreted_moves", 0)
    return monkeypatch


@pytest.mark.parametrize("budget", [10**9, 1000])  # all interpreted; cut short by the budget, then compiled
def test_the_estimator_gives_the_same_bits_either_way(fresh_process, budget):
    gram, b, c = _quadratic(6, 11)
    fresh_process.setattr(sa_module, "INTERPRETED_MOVES", 0)
    compiled = SimulatedAnnealing().anneal(gram, b, c, seed=9)
    assert sa_module._interpreted_moves == 0
    fresh_process.setattr(sa_module, "INTERPRETED_MOVES", budget)
    interpreted = SimulatedAnnealing().anneal(gram, b, c, seed=9)
    assert interpreted.x.tobytes() == compiled.x.tobytes() and interpreted[1:] == compiled[1:]
    moves = compiled.info.moves
    if budget > moves:
        assert sa_module._interpreted_moves == moves
    else:  # the budget is spent on the run it cut short: the next problem runs compiled
        assert budget <= sa_module._interpreted_moves < moves
        assert sa_module._interpreted(SimulatedAnnealing(), _inputs(gram, b, c, 1)) is None


def test_a_large_problem_runs_compiled_from_the_start(fresh_process):
    gram, b, c = _quadratic(12, 0)  # 25 unknowns
    assert b.size > sa_module.INTERPRETED_UNKNOWNS
    assert sa_module._interpreted(SimulatedAnnealing(), _inputs(gram, b, c, 1)) is None
    assert sa_module._interpreted_moves == 0


def test_a_loaded_compiled_kernel_is_used(monkeypatch):
    from shaketable._kernels import annealing  # noqa: F401

    monkeypatch.setattr(sa_module, "_interpreted_moves", 0)
    assert sa_module._compiled_loaded()
    gram, b, c = _quadratic(2, 0)
    assert sa_module._interpreted(SimulatedAnnealing(), _inputs(gram, b, c, 1)) is None
    assert sa_module._interpreted_moves == 0


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from([0.0, -0.0, 1.0, 1.0]),
                min_size=0, max_size=40))
def test_the_robust_scales_median_is_numpys(values):
    import warnings

    from shaketable.robust import _median

    x = np.array(values, dtype=np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an empty array's NaN, inf - inf
        ours, numpys = _median(x), float(np.median(x))
    assert np.float64(ours).tobytes() == np.float64(numpys).tobytes() or (np.isnan(ours) and np.isnan(numpys))


# --------------------------------------------------------------- the CSV split and pandas' parse

def _pandas(rows, sep, has_head):
    import pandas as pd

    first = rows[0][1]
    if has_head and sep == _tabletext.WHITESPACE:
        first = _tabletext.header_line_for_pandas(first)
    frame = pd.read_csv(io.StringIO("\n".join([first] + [ln for _, ln in rows[1:]])), sep=sep, header=None,
                        dtype=str, keep_default_na=False, skipinitialspace=True, engine="c")
    return csvfile._Frame(frame)


def _view(table):
    """What the reader takes from parsed rows: widths, the header's cells, each column, a units row."""
    out = [table.rows, table.columns, [str(v).strip() for v in table.first()],
           [table.column(i) for i in range(table.columns)]]
    if table.rows > 1:
        out.append([_tabletext.unit_cell(v if isinstance(v, str) else "") for v in table.rest().first()])
    return out


_CELL = st.sampled_from(["1", "-2.5", "3e4", "+.5", "1,5", "", " ", "0.001", "x", "Time (s)", "a [g]", "é", "\xa0",
                         "\x1a", "nan", "1.", "#", "'q'", "\\", "µs", "1 2", "\t"])


@st.composite
def _tables(draw):
    sep = draw(st.sampled_from([",", ";", "\t", _tabletext.WHITESPACE]))
    width = draw(st.integers(1, 4))
    lines = []
    for _ in range(draw(st.integers(1, 5))):
        cells = draw(st.lists(_CELL, min_size=width, max_size=width) | st.lists(_CELL, min_size=1, max_size=5))
        pad = draw(st.sampled_from(["", " ", "  ", "\t", " \t"]))
        line = (pad + (pad or " ").join(cells) + pad) if sep == _tabletext.WHITESPACE else sep.join(
            pad + c for c in cells)
        lines.append(line if line.strip() else "z" + line)
    return list(enumerate(lines, 1)), sep, draw(st.booleans())


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_tables())
def test_the_split_reads_the_cells_pandas_reads(table):
    rows, sep, has_head = table
    split = csvfile._split(rows, sep, has_head)
    if split is not None:  # else pandas reads it
        assert _view(split) == _view(_pandas(rows, sep, has_head))


@pytest.mark.parametrize("text", ['t,"a"\n0,1\n1,2\n', "t,a\n0,1\n1,2,3\n", "t a\n0 1\n1\xa02\n"])
def test_what_the_split_cannot_be_sure_of_goes_to_pandas(text):
    rows = list(enumerate(text.splitlines(), 1))
    sep = _tabletext.WHITESPACE if "," not in text else ","
    assert csvfile._split(rows, sep, True) is None


# --------------------------------------------------------------- a fresh process

_RUN = """
import io, json, runpy, sys, contextlib
sys.argv = ["shaketable"] + json.loads(sys.argv[1])
out = io.StringIO()
try:
    with contextlib.redirect_stdout(out):
        runpy.run_module("shaketable", run_name="__main__")
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "out": out.getvalue(), "modules": sorted(sys.modules)}))
"""


@pytest.fixture(scope="module")
def small_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("startup") / "rec.csv"
    t = np.arange(1000) / 1000.0
    a = 4 * np.sin(2 * np.pi * 5 * t) + 0.4 * np.sin(2 * np.pi * 10 * t + 0.3) + 0.01 * np.cos(2 * np.pi * 37 * t)
    np.savetxt(path, np.column_stack([t, a]), delimiter=",", header="time [s],accel [m/s^2]", comments="", fmt="%.17g")
    return path


def _fresh(argv):
    result = subprocess.run([sys.executable, "-c", _RUN, json.dumps([str(a) for a in argv])], capture_output=True,
                            text=True, timeout=300, check=True)
    return json.loads(result.stdout)


@pytest.mark.parametrize("method", ["sa", "ls"])
def test_a_small_estimate_loads_nothing_heavy(small_csv, method):
    fresh = _fresh(["estimate", small_csv, "--f0", "5", "--method", method, "--seed", "4", "--json"])
    assert fresh["code"] == 0
    loaded = sorted(set(HEAVY) & {m.split(".")[0] for m in fresh["modules"]})
    loaded += sorted(set(HEAVY_NUMPY) & set(fresh["modules"]))
    assert not loaded, f"a small estimate imported {loaded}"
    # and says what the library says in a process where everything is loaded
    import shaketable

    est = shaketable.estimate(small_csv, f0=5.0, method=method, seed=4)
    assert json.loads(fresh["out"])["harmonics"] == json.loads(json.dumps(est.to_dict()))["harmonics"]


def test_import_shaketable_loads_nothing_heavy():
    fresh = json.loads(subprocess.run(
        [sys.executable, "-c", "import json, sys, shaketable; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True, text=True, timeout=300, check=True).stdout)
    loaded = sorted(set(HEAVY) & {m.split(".")[0] for m in fresh}) + sorted(set(HEAVY_NUMPY) & set(fresh))
    assert not loaded, f"import shaketable imported {loaded}"
