name: highway_merge
description: >-
  highway-env's motorway merge (merge-v0): the ego drives in the right lane of a two-lane
  road past an on-ramp where a car merges in between the ego and the traffic ahead, a
  quarter of which are trucks. Stresses a track born on the ramp at an angle, a lateral
  manoeuvre into the ego's lane, and short-range occlusion of the traffic ahead by the
  merging car and the trucks.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: highway
  env: merge-v0
  ego: {lane_change: false}
  classes:
    truck: {fraction: 0.25}
occluders: []
sensor: {range_max: 80.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
