# CI for the RobMOT testbed: .ci/run on the Python matrix. Python 3.11 runs the whole job (the
# linters, the fast suite and the slow tests: about 27 min on 2 cores); 3.12 and 3.13 run the
# core tracker tests (tests/robmot) in a venv holding only the tracker's dependencies. Every
# install is pinned by constraints.txt. Copy this file into your fork as it is.
name: ci
on:
  push:
  pull_request:

jobs:
  test:
    runs-on: ubuntu-latest
    timeout-minutes: 90
    strategy:
      fail-fast: false
      matrix:
        python: ["3.11", "3.12", "3.13"]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python }}
          cache: pip                       # pip's download cache, keyed on these files
          cache-dependency-path: |
            constraints.txt
            pyproject.toml
      # numba keeps the compiled kernels in __pycache__ (*.nbi, *.nbc) and checks them against
      # each source file's modification time: a fresh checkout's sources get one fixed time,
      # so kernels compiled by an earlier run of the same sources load instead of recompiling
      # (about 100 s on 2 cores). robmot/_fast_aot*.so is the tracker's ahead-of-time module
      # (robmot/_kernels.py checks it against a hash of its sources).
      - name: Pin source times (for numba's cache)
        run: git ls-files -z '*.py' | xargs -0 touch -d '2000-01-01T00:00:00Z'
      - name: Compiled kernels
        uses: actions/cache@v4
        with:
          path: |
            robmot/**/__pycache__/*.nbi
            robmot/**/__pycache__/*.nbc
            robmot/_fast/__pycache__/kernels.key
            sim/**/__pycache__/*.nbi
            sim/**/__pycache__/*.nbc
            robmot/_fast_aot*.so
          key: kernels-${{ runner.os }}-py${{ matrix.python }}-${{ hashFiles('constraints.txt', 'robmot/**/*.py', 'sim/sensor/*.py') }}
      - name: Test (.ci/run)
        env:
          PY: python${{ matrix.python }}
          ROBMOT_CACHE: ${{ runner.temp }}/robmot-cache
        run: .ci/run ${{ matrix.python == '3.11' && 'whole' || 'core' }}
