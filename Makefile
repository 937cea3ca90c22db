# Two commands matter: `make demo` and `make test`. Both build .venv on first use.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install demo lint test bench fuzz soak clean

install: $(STAMP)

# Re-install only when the project's declaration changes (idempotent).
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q -e '.[test]'
	touch $(STAMP)

# The demo record: the paper's measured harmonic amplitudes (Table 3) with phases of
# our choosing, an offset, noise, and a table clock 0.4 % off the nominal 5 Hz.
DEMO_HARMONICS := --amplitudes 3.9830 0.4162 0.3510 0.1971 0.5824 0.3306 --phases -0.12 0.9 -2.1 0.4 2.6 -1.3

demo: install
	$(VENV)/bin/shaketable reproduce table2
	$(VENV)/bin/shaketable generate build/demo/distorted.csv $(DEMO_HARMONICS) \
		--f0 5.02 --duration 2.3 --offset 0.05 --noise-rms 0.02 --seed 2024
	$(VENV)/bin/shaketable estimate build/demo/distorted.csv --f0 5 --refine --seed 0 --plot build/demo/estimate.png
	@echo "figure written to build/demo/estimate.png"

# The style checks (pyproject.toml says which): ruff over the code, mypy over the package.
lint: install
	$(PY) -m ruff check src tests benchmarks fuzz
	$(PY) -m mypy

# The style checks first, then every test, the package's doctests and the README's examples.
test: lint
	$(PY) -m pytest -q

# Every benchmark runs, each in its own process; one table at the end (docs/benchmarks.md),
# benchmarks/results.json and results.png; the target fails if any missed its targets.
bench: install
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) build .pytest_cache .hypothesis

# Fuzz every reader with atheris (not part of `make test`): FUZZ_RUNS executions per harness.
FUZZ_RUNS ?= 100000
fuzz: install
	$(PY) -m pip install --disable-pip-version-check -q 'atheris>=2.3'
	$(PY) fuzz/run.py --runs $(FUZZ_RUNS)

# Long runs (minutes): trackers over 1e7 samples, the canceller over 600 s, batch over 10,000 files.
soak: install
	$(PY) benchmarks/soak.py
