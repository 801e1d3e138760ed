"""Occlusion length: which study parameter sets it, and how many frames it really hides a car.

A study sweeps an occlusion *knob* (e.g. `source.actors.1.stops.0.wait`, the stand time of
the occluder in scenarios/occlusion_length.yaml); the report does not trust a formula for what
the knob does. It rebuilds each (scenario, knob value) with the study's overrides, runs the
truth source and the sensor model (no tracker: cheap) and measures, from the sensor's
`evaluable` mask, every vehicle's longest *interior* hidden episode: consecutive frames not
evaluable (fully hidden, out of range or view) with evaluable frames before and after it.
The occlusion length of a setting is the longest such episode over its vehicles.
"""
from __future__ import annotations

import json
import re

import numpy as np

OCCLUSION_PATTERN = re.compile(r"(occlu|hidden|\.wait$)")


def occlusion_key(params: list[str], varies) -> str | None:
    """The swept parameter that sets an occlusion length, by name (see OCCLUSION_PATTERN)."""
    return next((p for p in params if OCCLUSION_PATTERN.search(p) and varies(p)), None)


def longest_interior_gap(evaluable: np.ndarray) -> int:
    """Longest run of False with a True on both sides (0 if none)."""
    ev = np.asarray(evaluable, bool)
    seen = np.nonzero(ev)[0]
    if len(seen) < 2:
        return 0
    gaps = np.diff(seen) - 1
    return int(gaps.max()) if len(gaps) else 0


def hidden_frames(scenario: str, overrides: dict, seed: int) -> dict[int, int]:
    """{vehicle id: its longest interior hidden episode [frames]} for one setting."""
    # imported here, not at the top: start-up (loads yaml)
    from sim.run.runner import all_occluders, load_scenario_truth, make_sensor
    from sim.run.scenario import load_scenario

    sets = [f"{k}={_yaml_scalar(v)}" for k, v in overrides.items()] + [f"seed={seed}"]
    s = load_scenario(scenario, sets)
    truth = load_scenario_truth(s)
    sensor = make_sensor(s, all_occluders(s, truth))
    masks: dict[int, list[bool]] = {}
    for tf in truth.frames:
        sf = sensor.observe(tf)
        present = dict(zip(tf.ids.tolist(), sf.evaluable.tolist(), strict=False))
        for vid in set(masks) | set(present):
            masks.setdefault(vid, []).append(bool(present.get(vid, False)))
    return {vid: longest_interior_gap(np.array(m)) for vid, m in sorted(masks.items())}


def _yaml_scalar(v) -> str:
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v).lower() \
        if isinstance(v, bool) else str(v)


def measure(res, key: str) -> tuple[dict, list[str]]:
    """{(scenario, knob value): (frames, vehicle id)} over the study's settings, and notes.

    The study's fixed overrides that change geometry (every parameter other than the knob
    that is constant within the setting) are applied too; noise does not change the mask, so
    one seed (the first of the setting) is measured."""
    out, notes = {}, []
    geometry = [p for p in res.params if p.startswith(("source.", "occluders", "sensor.",
                                                       "duration", "dt"))]
    for scen in res.values("scenario"):
        for value in res.values(key, res.where(scenario=scen)):
            rows = res.where(scenario=scen, **{key: value})
            first = min(rows, key=lambda r: r["seed"])
            ov = {p: first[p] for p in geometry if first.get(p) is not None}
            try:
                per_vehicle = hidden_frames(scen, ov, first["seed"])
            except Exception as exc:   # a scenario that cannot be rebuilt here: say so
                notes.append(f"could not rebuild {scen} with {key}={value} to measure the "
                             f"hidden frames ({type(exc).__name__}: {exc})")
                return {}, notes
            vid, frames = max(per_vehicle.items(), key=lambda kv: kv[1], default=(None, 0))
            out[(scen, value)] = (frames, vid)
    return out, notes
