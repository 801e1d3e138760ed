# Flagship 3 — what the authors' code choices are worth (DESIGN.md, "what the authors' public
# C++ code does"): each switch of robmot changed one at a time against the paper's formulation,
# and all four at once (the authors' code); plus two readings the paper leaves open
# (certainty_as, hungarian_cost):
#   output         online (paper)     vs retrospective (code: every frame of ever-confirmed tracks)
#   validity_score paper: s           vs code: max(s, 1)
#   association    hungarian (paper)  vs greedy nearest neighbour (code)
#   report_box     filtered state     vs the detection box itself (code)
# Each scenario keeps its own detector profile and preset.
#   robmot study scenarios/studies/flagship_code_choices.yaml --out runs/flagship_code_choices \
#     && robmot report runs/flagship_code_choices --publish reports/code_choices
name: flagship_code_choices
description: >
  The authors' C++ choices one at a time against the paper's formulation (online output, paper
  validity score, Hungarian association, filtered boxes), and all four together, on five
  scripted scenarios, 6 seeds.
scenarios: [parked_drift, prolonged_occlusion, ghost_storm, dense_traffic, distant_objects]
trackers: [robmot]
seeds: {count: 6, start: 0}
list:
  - {tracker.set.output: online}                  # the default: every switch as the paper
  - {tracker.set.output: retrospective}
  - {tracker.set.validity_score: code}
  - {tracker.set.association: greedy}
  - {tracker.set.report_box: detection}
  - {tracker.set.certainty_as: std}               # what the paper leaves open: σ_est as 4 m, not 4 m²
  - {tracker.set.hungarian_cost: max_matches}     # ... and how the assignment prices pairs beyond σ
  - {tracker.set.output: retrospective, tracker.set.validity_score: code,
     tracker.set.association: greedy, tracker.set.report_box: detection}
