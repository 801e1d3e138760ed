# Two entry points (README "Quick start"): `make demo` and `make test`; `make lint` for robmot/;
# `make test-matrix` for the Pythons 3.11-3.13 (README "Tests").
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
LINT    := $(VENV)/.installed-lint
KERNELS := $(VENV)/.kernels
# what the compiled kernels are built from: an edit to any of these recompiles them
KERNEL_SOURCES := $(wildcard robmot/_fast/*.py) robmot/_aot.py robmot/params.py robmot/validity.py robmot/cache.py robmot/assignment.py $(wildcard sim/sensor/*.py) sim/metrics/kernels.py

.PHONY: setup kernels demo test lint bench bench-check bench-record profiles sim-to-real-reports clean test-matrix

$(STAMP): pyproject.toml constraints.txt
	@command -v $(PY) >/dev/null || { echo "error: $(PY) not found (Python 3.11 or later is required: make PY=python3.12 ...)"; exit 1; }
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt -e ".[all,test]"
	@touch $(STAMP)

# the lint group (ruff, mypy: pyproject.toml) on top of the same environment
$(LINT): $(STAMP)
	$(BIN)/pip install -q -c constraints.txt -e ".[all,test,lint]"
	@touch $(LINT)

# numba's JIT cache and the tracker's ahead-of-time module (README "Backends")
$(KERNELS): $(STAMP) $(KERNEL_SOURCES)
	$(BIN)/python -m sim.warmup
	@touch $(KERNELS)

setup: $(KERNELS)

kernels:
	@rm -f $(KERNELS)
	@$(MAKE) --no-print-directory $(KERNELS)

# the main job: the demo study (RobMOT vs its ablations vs the oracle, with its report),
# then RobMOT on the real PV-RCNN detections of KITTI, scored on the KITTI val labels
demo: $(KERNELS)
	$(BIN)/robmot study demo --out out/demo-study
	$(BIN)/robmot track data/kitti/detections/pvrcnn out/demo-kitti --preset pvrcnn \
	    --calib data/kitti/calib --eval val

# the whole test suite: default (fast) tests, then the slow ones
test: $(KERNELS)
	$(BIN)/python -m pytest
	$(BIN)/python -m pytest -m slow || [ $$? -eq 5 ]

# ruff on the whole tree (robmot/, sim/, tests/, benchmarks/) and mypy --strict on the tracker
# library and sim/base, sim/io, sim/kitti (their configuration: pyproject.toml)
lint: $(LINT)
	$(BIN)/ruff check
	$(BIN)/mypy

bench: $(KERNELS)
	$(BIN)/robmot bench

# a quick subset of the benchmarks against benchmarks/figures.json: fails when a figure is more
# than 1.5x its committed value (docs/benchmarks.md "Guarded figures"); bench-record rewrites it
bench-check: $(KERNELS)
	$(BIN)/python benchmarks/bench_check.py

bench-record: $(KERNELS)
	$(BIN)/python benchmarks/bench_check.py --record --markdown

# the detector profiles of data/profiles, fitted on train-minus-val (docs/sim_to_real.md)
profiles: $(KERNELS)
	for d in casa pointrcnn pvrcnn second; do \
	    $(BIN)/robmot fit-profile --labels data/kitti/label_02 --detections data/kitti/detections/$$d \
	        --out data/profiles/$$d.yaml || exit 1; done
	$(BIN)/robmot fit-profile --derive-virconv data/profiles/pvrcnn.yaml --out data/profiles/virconv.yaml

# everything that reads the profiles' effects: the sim-to-real certificate (levels and effects,
# reports/sim_to_real with effects.json), then the four flagship study reports, which set its
# rows beside their synthetic numbers (their studies are deterministic: runs/ is resumed)
FLAGSHIP := flagship_dt:dt_ablation flagship_validity:validity_ablation \
            flagship_code_choices:code_choices flagship_occlusion:prolonged_occlusion
sim-to-real-reports: $(KERNELS)
	$(BIN)/robmot sim-to-real
	for f in $(FLAGSHIP); do s=$${f%%:*}; r=$${f##*:}; \
	    $(BIN)/robmot study scenarios/studies/$$s.yaml --out runs/$$s --no-report --quiet && \
	    $(BIN)/robmot report runs/$$s --publish reports/$$r || exit 1; done

# Each Python of the matrix in its own venv (.venv-py311, .venv-py312, .venv-py313), under
# constraints.txt: the core tracker tests (tests/robmot) with the tracker's own dependencies
# only (its ahead-of-time kernels built for that Python: numba.pycc needs setuptools on 3.12+,
# the `aot` extra), then (MATRIX_SUITE=fast, the default) the testbed's extras and its default
# (fast) suite. Point at other interpreters with PY311=... PY312=... PY313=...; MATRIX_SUITE=core
# runs the core tests alone. Without PY312/PY313, .ci/find-python looks for them: python3.12 on
# PATH when it runs (a pyenv shim of an unselected version does not, and is skipped), else the
# newest $(pyenv root)/versions/3.12.*; e.g. `make test-matrix PY313=/opt/py313/bin/python3.13`.
PY311        ?= $(PY)
ifeq ($(origin PY312),undefined)
PY312        := $(shell .ci/find-python 3.12)
endif
ifeq ($(origin PY313),undefined)
PY313        := $(shell .ci/find-python 3.13)
endif
MATRIX_SUITE ?= fast
PYTEST       := python -m pytest -q -p no:cacheprovider

test-matrix: matrix-311 matrix-312 matrix-313

matrix-%:
	@test -n "$(PY$*)" && command -v $(PY$*) >/dev/null || { echo "error: PY$*='$(PY$*)': no such Python found (make test-matrix PY$*=/path/to/python, or pyenv install it)"; exit 1; }
	@test -x .venv-py$*/bin/python || $(PY$*) -m venv .venv-py$*
	.venv-py$*/bin/pip install -q -c constraints.txt -e ".[test,aot]"
	.venv-py$*/bin/python -m robmot._aot
	.venv-py$*/bin/$(PYTEST) tests/robmot
	@if [ "$(MATRIX_SUITE)" = fast ]; then \
	    .venv-py$*/bin/pip install -q -c constraints.txt -e ".[all,test]" && \
	    .venv-py$*/bin/$(PYTEST); fi

clean:
	rm -rf $(VENV) .venv-py311 .venv-py312 .venv-py313 out .pytest_cache .mypy_cache .ruff_cache
