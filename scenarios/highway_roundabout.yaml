name: highway_roundabout
description: >-
  highway-env's two-lane roundabout (roundabout-v0): the ego enters from the south and
  leaves by an exit while other vehicles enter, circulate and exit around it. Stresses
  tracking through tight curves (the constant-acceleration model against turning
  vehicles) and targets crossing in front of the ego at short range.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: highway
  env: roundabout-v0
  classes:
    van: {fraction: 0.2}
occluders: []
sensor: {range_max: 80.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
