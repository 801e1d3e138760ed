# Two entry points (README "Quick start"): `make demo` and `make test`.
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: setup kernels demo test bench clean

$(STAMP): pyproject.toml constraints.txt
	@command -v $(PY) >/dev/null || { echo "error: $(PY) not found (Python 3.11 is required)"; exit 1; }
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt -e ".[test]"
	$(BIN)/python -m sim.warmup
	@touch $(STAMP)

setup: $(STAMP)

# after editing robmot/_fast.py: recompile the JIT cache and rebuild the ahead-of-time module
kernels: $(STAMP)
	$(BIN)/python -m sim.warmup

# the main job: the demo study (RobMOT vs its ablations vs the oracle, with its report),
# then RobMOT on the real CasA detections
demo: $(STAMP)
	$(BIN)/robmot study demo --out out/demo-study
	$(BIN)/robmot track ../shared/data/kitti-detections/casa out/demo-casa --preset casa

# the whole test suite: default (fast) tests, then the slow ones
test: $(STAMP)
	$(BIN)/python -m pytest
	$(BIN)/python -m pytest -m slow || [ $$? -eq 5 ]

bench: $(STAMP)
	$(BIN)/robmot bench

clean:
	rm -rf $(VENV) out .pytest_cache
