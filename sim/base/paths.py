"""Where the testbed's own files live: the one REPO_ROOT and data location.

Every default that names a shipped file (a named scenario, study or regression suite, a
detector profile, the vendored KITTI data, a benchmark script) is built from these names, so
the layout is written down once:

    REPO_ROOT      the folder holding scenarios/ and data/ (the checkout's root)
    SCENARIO_DIR   scenarios/            named scenarios (`robmot run NAME`)
    STUDY_DIR      scenarios/studies/    named studies (`robmot study NAME`)
    REGRESS_DIR    scenarios/regress/    the regression suite and its baselines
    DATA_DIR       data/
    PROFILE_DIR    data/profiles/        the fitted detector profiles (`noise: {profile: NAME}`)
    KITTI_DIR      data/kitti/           the vendored KITTI data (data/kitti/README.md)
    BENCH_DIR      benchmarks/           the benchmark scripts (`robmot bench`)
"""
from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
SCENARIO_DIR = REPO_ROOT / "scenarios"
STUDY_DIR = SCENARIO_DIR / "studies"
REGRESS_DIR = SCENARIO_DIR / "regress"
DATA_DIR = REPO_ROOT / "data"
PROFILE_DIR = DATA_DIR / "profiles"
KITTI_DIR = DATA_DIR / "kitti"
BENCH_DIR = REPO_ROOT / "benchmarks"
