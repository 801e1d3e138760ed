"""The published reports, each one shape: run(...) -> results, then
write_report(results, out, ...).

kitti_real     `robmot reproduce`: the paper's KITTI validation tables -> reports/kitti_real
range_dt       `robmot reproduce range_dt`: range-adaptive D_t -> reports/range_adaptive_dt
peers          `robmot reproduce peers`: RobMOT against CasTrack and AB3DMOT -> reports/peers
sim_to_real    `robmot sim-to-real`: the replayed detectors against the real ones
online_tuning  `robmot tune-online`: online presets tuned per detector -> reports/online_tuning
assa_gap       the diagnostic behind docs/sim_to_real_gap.md (python -m sim.experiments.assa_gap)
kitti_val      what they share: scoring on KITTI val
"""
