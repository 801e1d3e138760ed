# occlusion_range — occlusion_length at a chosen distance, straight ahead (where a KITTI
# detector sees: the fitted profiles crop the point cloud to the camera's view): a car parked
# R metres ahead of the waiting ego, across a side road, is hidden by a van (2 m tall, so the
# height-aware sensor cannot see over it) that drives along the crossing lane, brakes to a
# stand right in front of it, waits `source.actors.1.stops.0.wait` seconds and drives on. The
# distance is set by the car's start [R, 0] and the van's lane start [R - 2.2, -56] together
# (scenarios/studies/range_dt_occlusion.yaml lists 20, 40, 60 m); the van's shadow covers the
# car at every R because the van is nearer and longer. For the
# range-adaptive D_t study (reports/range_adaptive_dt): drift of a distant occluded car, and
# re-identification vs occlusion length.
name: occlusion_range
description: >
  A parked car R metres away (default 20) hidden by a van that stops in front of it for
  `source.actors.1.stops.0.wait` seconds; the waiting ego sees it before and after. Drift and
  re-identification of a distant occluded car.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego: {start: [0.0, 0.0], heading_deg: 0, speed: 0.0}    # waiting at a red light
  actors:
    - {id: 1, kind: parked, start: [20.0, 0.0], heading_deg: 90}   # the hidden car, R = 20 m
    - {id: 2, kind: van, start: [17.8, -56.0], heading_deg: 90, speed: 8.0,  # 2.2 m nearer
       stops: [{t: 6.0, decel: 4.0, wait: 3.0, accel: 3.0}]}
sensor: {range_max: 80.0, fov_deg: 360.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
