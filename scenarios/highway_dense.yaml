name: highway_dense
description: >-
  Dense four-lane motorway traffic from highway-env (highway-v0): 30 vehicles around the
  ego, 15 % trucks and 10 % vans, all changing lanes with MOBIL. Stresses many close
  targets, frequent mutual occlusion by trucks, and lane changes next to the ego; it is
  also the highway-env speed benchmark's scene.
seed: 0
duration: 30.0        # [s]
dt: 0.1               # [s]
source:
  name: highway
  env: highway-v0
  config: {lanes_count: 4, vehicles_count: 30, vehicles_density: 1.5}
  classes:
    truck: {fraction: 0.15}
    van: {fraction: 0.10}
occluders: []
sensor: {range_max: 80.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
