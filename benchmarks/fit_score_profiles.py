"""Re-derive the detector score profiles from the real KITTI detections and print them.

    .venv/bin/python benchmarks/fit_score_profiles.py [DATA_DIR]
    .venv/bin/python benchmarks/fit_score_profiles.py --check [DATA_DIR]

DATA_DIR defaults to data/kitti/detections (vendored in the repository).
Paste the printed constants into sim/sensor/em/profiles.py (`_FITTED`): the retired "-em"
profiles (sim/sensor/em says why).

--check instead runs the sensor model on a KITTI-like scene (90° FOV, cars 5-70 m ahead, the
profile's default clutter) and prints the simulated score distribution beside the real one.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from sim.sensor.em.profiles import fit_profile, load_kitti_scores  # noqa: E402


def check(data: Path) -> None:
    from sim.base.frames import KIND_CODE, TruthFrame
    from sim.sensor import NoiseConfig, SensorConfig, SensorModel

    rng = np.random.default_rng(0)
    n = 8
    for name in ("casa", "pointrcnn", "pvrcnn", "virconv", "second"):
        m = SensorModel(SensorConfig(fov_deg=90.0), NoiseConfig(profile=name), [],
                        np.random.SeedSequence(1))
        scores = []
        for k in range(2000):
            r, th = rng.uniform(5, 70, n), rng.uniform(-0.6, 0.6, n)
            tf = TruthFrame(
                frame=k,
                t=0.1 * k,
                ids=np.arange(n),
                lwh=np.tile([4.2, 1.7, 1.5], (n, 1)),
                xyz=np.column_stack([r * np.cos(th), r * np.sin(th), np.zeros(n)]),
                yaw=rng.uniform(-np.pi, np.pi, n),
                velocity=np.zeros((n, 2)),
                kind=np.full(n, KIND_CODE["car"], np.int8),
                ego_pose=np.eye(4),
            )
            scores.append(m.observe(tf).detections.score)
        s = np.concatenate(scores)
        line = f"{name:10s} sim : mean {s.mean():6.2f}  neg {(s < 0).mean():4.0%}  " \
               f"q10/50/90 {np.quantile(s, [.1, .5, .9]).round(2)}"
        if (data / name).is_dir():
            real, _, _ = load_kitti_scores(data / name)
            line += f"\n{'':10s} real: mean {real.mean():6.2f}  neg {(real < 0).mean():4.0%}  " \
                    f"q10/50/90 {np.quantile(real, [.1, .5, .9]).round(2)}"
        print(line)


def main(argv: list[str]) -> int:
    root = Path(__file__).resolve().parents[1]
    if len(argv) > 1 and argv[1] == "--check":
        argv = argv[1:]
        data = Path(argv[1]) if len(argv) > 1 else root / "data" / "kitti" / "detections"
        check(data)
        return 0
    data = Path(argv[1]) if len(argv) > 1 else root / "data" / "kitti" / "detections"
    fits = {}
    for name in ("pointrcnn", "pvrcnn", "second", "casa"):
        s, r, n = load_kitti_scores(data / name)
        # CasA: true weight fixed to the others' mean true boxes per frame (same scenes)
        tpf = round(float(np.mean([f.true_per_frame for f in fits.values()])), 2) \
            if name == "casa" else None
        p = fits[name] = fit_profile(name, s, r, n, true_per_frame=tpf)
        if tpf is not None:
            print(f"# casa: true-component weight fixed to {tpf} boxes/frame")
        print(f"# {name}: {s.size} boxes, {n} frames, mean {s.mean():.2f}, "
              f"{(s < 0).mean():.0%} negative, range {s.min():.2f}..{s.max():.2f}")
        print(f'    "{name}": dict(\n        true_q={[float(x) for x in p.true_q]},\n'
              f'        false_q={[float(x) for x in p.false_q]},\n'
              f'        range_slope={p.range_slope}, range_ref={p.range_ref}, '
              f'false_per_frame={p.false_per_frame}, true_per_frame={p.true_per_frame}),')
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
