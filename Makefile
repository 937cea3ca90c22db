# Two commands matter: `make demo` and `make test`. Both build .venv on first use.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install demo test bench clean

install: $(STAMP)

# Re-install only when the project's declaration changes (idempotent).
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q -e '.[test]'
	touch $(STAMP)

demo: install
	$(VENV)/bin/shaketable reproduce table2
	$(PY) examples/demo_signal.py build/demo/distorted.csv
	$(VENV)/bin/shaketable estimate build/demo/distorted.csv --f0 5 --seed 0 --plot build/demo/estimate.png
	@echo "figure written to build/demo/estimate.png"

test: install
	$(PY) -m pytest -q

bench: install
	$(PY) benchmarks/bench_sa.py

clean:
	rm -rf $(VENV) build .pytest_cache .hypothesis
