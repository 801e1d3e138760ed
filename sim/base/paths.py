"""Where the testbed's own files live: the one REPO_ROOT and data location, and the cache.

Every default that names a shipped file (a named scenario, study or regression suite, a
detector profile, the vendored KITTI data, a benchmark script) is built from these names, so
the layout is written down once:

    REPO_ROOT      the folder holding scenarios/ and data/: the checkout's root, or in an
                   installed wheel the package's copy of both (sim/_shipped/, found with
                   importlib.resources; pyproject.toml maps the two folders there)
    SCENARIO_DIR   scenarios/            named scenarios (`robmot run NAME`)
    STUDY_DIR      scenarios/studies/    named studies (`robmot study NAME`)
    REGRESS_DIR    scenarios/regress/    the regression suite and its baselines
    DATA_DIR       data/
    PROFILE_DIR    data/profiles/        the fitted detector profiles (`noise: {profile: NAME}`)
    KITTI_DIR      data/kitti/           the vendored KITTI data (data/kitti/README.md)
    CHECKOUT       the checkout's root, None in an installed wheel
    BENCH_DIR      benchmarks/           the benchmark scripts (`robmot bench`; checkout only)

and where the testbed keeps what it can recompute (`cache_root()`): the truth cache (truth/,
sim/truth/cache.py) and SUMO's built networks (sumo_net/, sim/truth/sumo.py), in the user's
cache folder, never inside the install or a checkout: $ROBMOT_CACHE when set, else
$XDG_CACHE_HOME/robmot (XDG_CACHE_HOME when it is an absolute path, the XDG rule), else
~/.cache/robmot.

`python -m sim.base.paths` prints them.
"""
from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

_CHECKOUT = Path(__file__).resolve().parents[2]


def _shipped() -> Path | None:
    """sim/_shipped/ of an installed wheel (its scenarios/ and data/), None in a checkout."""
    root = resources.files("sim") / "_shipped"
    return Path(str(root)) if root.is_dir() else None


_SHIPPED = _shipped()
INSTALLED = _SHIPPED is not None     # running from an installed wheel, not from a checkout
REPO_ROOT = _SHIPPED if _SHIPPED is not None else _CHECKOUT
CHECKOUT = None if INSTALLED else _CHECKOUT
SCENARIO_DIR = REPO_ROOT / "scenarios"
STUDY_DIR = SCENARIO_DIR / "studies"
REGRESS_DIR = SCENARIO_DIR / "regress"
DATA_DIR = REPO_ROOT / "data"
PROFILE_DIR = DATA_DIR / "profiles"
KITTI_DIR = DATA_DIR / "kitti"
BENCH_DIR = _CHECKOUT / "benchmarks"

# the line `robmot COMMAND --help` ends with, for the commands that cache truth
CACHE_HELP = ("cache: simulated truth (and SUMO networks) are kept in $ROBMOT_CACHE when set, "
              "else $XDG_CACHE_HOME/robmot or ~/.cache/robmot; delete it at any time")


def cache_root() -> Path:
    """The testbed's cache folder (see the module docstring); not created here."""
    env = os.environ.get("ROBMOT_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "robmot"


def main() -> int:
    where = "an installed wheel" if INSTALLED else "a checkout"
    print(f"running from {where}")
    for name in ("REPO_ROOT", "SCENARIO_DIR", "STUDY_DIR", "REGRESS_DIR", "PROFILE_DIR",
                 "KITTI_DIR"):
        print(f"{name:13s} {globals()[name]}")
    print(f"{'cache':13s} {cache_root()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
