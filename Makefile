# Two entry points (README "Quick start"): `make demo` and `make test`; `make lint` for robmot/.
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
LINT    := $(VENV)/.installed-lint
KERNELS := $(VENV)/.kernels
# what the compiled kernels are built from: an edit to any of these recompiles them
KERNEL_SOURCES := $(wildcard robmot/_fast/*.py) robmot/_aot.py robmot/params.py robmot/validity.py robmot/cache.py robmot/assignment.py $(wildcard sim/sensor/*.py)

.PHONY: setup kernels demo test lint bench profiles clean

$(STAMP): pyproject.toml constraints.txt
	@command -v $(PY) >/dev/null || { echo "error: $(PY) not found (Python 3.11 is required)"; exit 1; }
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

# ruff and mypy --strict on the tracker library (their configuration: pyproject.toml)
lint: $(LINT)
	$(BIN)/ruff check
	$(BIN)/mypy

bench: $(KERNELS)
	$(BIN)/robmot bench

# the detector profiles of data/profiles, fitted on train-minus-val (docs/sim_to_real.md)
profiles: $(KERNELS)
	for d in casa pointrcnn pvrcnn second; do \
	    $(BIN)/robmot fit-profile --labels data/kitti/label_02 --detections data/kitti/detections/$$d \
	        --out data/profiles/$$d.yaml || exit 1; done
	$(BIN)/robmot fit-profile --derive-virconv data/profiles/pvrcnn.yaml --out data/profiles/virconv.yaml

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
