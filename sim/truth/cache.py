"""Truth cache: simulate once, perturb many times.

A truth sequence is keyed by a hash of (source name, source version, source settings, dt,
n_frames, seed) and stored as ONE .npz of concatenated struct-of-arrays with frame offsets
(plus the source's occluders) under `truth/` of the testbed's cache folder (`$ROBMOT_CACHE`,
else `$XDG_CACHE_HOME/robmot` or `~/.cache/robmot`: sim.base.paths.cache_root).
Writes are atomic (temporary file + rename), so a crash never leaves a half file; a file that
does not load, or whose stored key differs, is treated as a miss and rewritten.
"""
from __future__ import annotations

import hashlib
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.base.frames import TruthFrame
from sim.base.paths import cache_root
from sim.io.files import atomic_file
from sim.truth.base import get_source_factory

FORMAT = "1"   # bump when the file layout changes


@dataclass(frozen=True, eq=False)
class Truth:
    frames: list[TruthFrame]
    occluders: list[np.ndarray]   # the source's own static occluders (BEV polygons, world m)
    source_version: str
    key: str
    cache_hit: bool
    resolved_settings: dict | None  # the source's fully resolved settings, when it offers them


def cache_dir() -> Path:
    return cache_root() / "truth"


def cache_key(source_name: str, version: str, settings: dict, *, dt: float, n_frames: int,
              seed: int) -> str:
    blob = json.dumps({"format": FORMAT, "source": source_name, "version": version,
                       "settings": settings, "dt": dt, "n_frames": n_frames, "seed": seed},
                      sort_keys=True, separators=(",", ":"), default=_jsonable)
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not serialisable in a cache key: {type(x).__name__}")


def load_truth(source_name: str, settings: dict, *, where: str, seed: int, dt: float,
               n_frames: int, use_cache: bool = True, directory: Path | None = None) -> Truth:
    """The truth sequence of a source, from the cache when it is there."""
    source = get_source_factory(source_name)(settings, where=where, seed=seed, dt=dt,
                                             n_frames=n_frames)
    key = cache_key(source_name, source.version, settings, dt=dt, n_frames=n_frames, seed=seed)
    resolved = source.resolved_settings() if hasattr(source, "resolved_settings") else None
    path = (directory or cache_dir()) / f"{source_name}-{key}.npz"
    if use_cache:
        hit = _read(path, key)
        if hit is not None:
            frames, occluders = hit
            return Truth(frames, occluders, source.version, key, True, resolved)
    frames = list(source.frames())
    occluders = [np.asarray(o, dtype=np.float64) for o in getattr(source, "occluders", [])]
    if use_cache:
        try:
            _write(path, key, frames, occluders)
        except OSError as exc:  # a cache is an optimisation: an unwritable one must not fail a run
            warnings.warn(f"truth cache not written ({exc})", stacklevel=2)
    return Truth(frames, occluders, source.version, key, False, resolved)


# --------------------------------------------------------------------------------------------
# file layout: every per-vehicle array concatenated over frames, `offsets` (F+1,) delimits them
# --------------------------------------------------------------------------------------------
_PER_VEHICLE = ("ids", "xyz", "lwh", "yaw", "velocity", "kind")


def pack(frames: list[TruthFrame], occluders: list[np.ndarray]) -> dict[str, np.ndarray]:
    counts = np.array([len(f) for f in frames], dtype=np.int64)
    arrays = {
        "offsets": np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        "frame": np.array([f.frame for f in frames], dtype=np.int64),
        "t": np.array([f.t for f in frames], dtype=np.float64),
        "ego_pose": np.stack([f.ego_pose for f in frames]) if frames else np.zeros((0, 4, 4)),
    }
    for name in _PER_VEHICLE:
        parts = [getattr(f, name) for f in frames]
        arrays[name] = np.concatenate(parts) if parts else np.zeros(0)
    occ_counts = np.array([len(o) for o in occluders], dtype=np.int64)
    arrays["occ_offsets"] = np.concatenate([[0], np.cumsum(occ_counts)]).astype(np.int64)
    arrays["occ_xy"] = np.concatenate(occluders) if occluders else np.zeros((0, 2))
    return arrays


def unpack(arrays) -> tuple[list[TruthFrame], list[np.ndarray]]:
    off = arrays["offsets"]
    per = {name: arrays[name] for name in _PER_VEHICLE}
    frames = [TruthFrame(frame=int(arrays["frame"][i]), t=float(arrays["t"][i]),
                         ego_pose=arrays["ego_pose"][i],
                         **{name: per[name][off[i]:off[i + 1]] for name in _PER_VEHICLE})
              for i in range(len(off) - 1)]
    occ_off, occ = arrays["occ_offsets"], arrays["occ_xy"]
    return frames, [occ[occ_off[i]:occ_off[i + 1]] for i in range(len(occ_off) - 1)]


def _read(path: Path, key: str):
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key:
                return None
            return unpack({k: z[k] for k in z.files})
    except (OSError, KeyError, ValueError, EOFError):
        return None    # absent or unreadable: a miss (rewritten below)
    except Exception:  # a corrupt zip raises zipfile.BadZipFile and friends
        return None


def _write(path: Path, key: str, frames, occluders) -> None:
    with atomic_file(path) as fh:
        np.savez(fh, key=np.array(key), **pack(frames, occluders))
