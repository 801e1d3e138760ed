"""What a scenario's truth source is built from: its settings and its seed.

One root seed per run, split into N_STREAMS independent SeedSequence children (truth source,
sensor + noise, tracker). sim/run/runner.py (a run) and sim/run/replay.py (a KITTI replay's labels)
both build the truth source from these; they live here so neither imports the other.
"""
from __future__ import annotations

from dataclasses import asdict

import numpy as np

from sim.io.files import plain as _plain
from sim.run.scenario import Scenario

N_STREAMS = 3  # SeedSequence children: truth source, sensor + noise, tracker


def seed_streams(seed: int) -> list[np.random.SeedSequence]:
    return np.random.SeedSequence(seed).spawn(N_STREAMS)


def truth_seed(seed: int) -> int:
    """The integer seed the truth source gets (32 bits: simulators such as SUMO take that)."""
    return int(seed_streams(seed)[0].generate_state(1, np.uint32)[0])


def source_settings(scenario: Scenario) -> dict:
    """The truth source's settings: the scenario's, and for a KITTI replay the detector
    profile's head_start section when it has one (sim/truth/kitti.py; a profile without it,
    or a scenario that sets source.head_start itself, leaves them as they are)."""
    settings = scenario.source_settings
    if scenario.source_name != "kitti" or "head_start" in settings:
        return settings

    from sim.sensor.profiles import get_profile  # start-up: loads numpy, scipy, numba

    hs = getattr(get_profile(scenario.noise.profile), "head_start", None)
    if hs is None:
        return settings
    return {**settings, "head_start": _plain(asdict(hs))}
