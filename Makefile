# Two entry points: `make demo` (a paper study end to end, plots included) and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# the lock: the versions the committed manifest, benchmarks and CI were made with (empty: pyproject ranges)
CONSTRAINTS ?= $(wildcard .ci/constraints.txt)
PIN := $(if $(CONSTRAINTS),-c $(CONSTRAINTS))

$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]' $(PIN)
	touch $(STAMP)

install: $(STAMP)

# rebuild fmus/ with the locked versions (what tests/unit/export/test_manifest.py compares against)
fmus: $(STAMP)
	$(BIN)/cosim build-fmus

# write the lock from the current environment, after a deliberate upgrade
lock: $(STAMP)
	@{ sed -n '1,3p' .ci/constraints.txt; $(BIN)/pip freeze --all --exclude-editable | grep -v "^pip=="; } > .ci/constraints.txt.new
	mv .ci/constraints.txt.new .ci/constraints.txt

demo: $(STAMP)
	$(BIN)/cosim run studies/paper/7_8_antipodal_start.yaml --out out/demo
	@echo "plots and results: out/demo/ (trajectory.png, position.png, motion.png, controls.png, summary.json)"

test: $(STAMP)
	@if [ "$$(id -u)" = 0 ] && ! ldconfig -p | grep -q libtbb.so.12; then \
		(apt-get update -qq && apt-get install -y -qq libtbb12) || echo "warning: libtbb12 not installed: ecos (ecospy) tests are skipped"; fi
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 -q

bench: $(STAMP)
	@if [ "$$(id -u)" = 0 ] && ! ldconfig -p | grep -q libtbb.so.12; then \
		(apt-get update -qq && apt-get install -y -qq libtbb12) || echo "warning: libtbb12 not installed: ecos (ecospy) tests are skipped"; fi
	$(BIN)/pip install -q -e '.[dev,bench]' $(PIN)
	@for script in benchmarks/*.py; do echo "== $$script"; OMP_NUM_THREADS=1 $(BIN)/python $$script || exit 1; done

.PHONY: install demo test bench fmus lock
