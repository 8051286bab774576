# Study chapters too long for nbval on every `make test` (chapters 06 onward: Monte Carlo
# ensembles). tests/test_chapters.py runs each of them top to bottom with papermill, with the
# small parameters below injected into its `parameters` cell, in a temporary copy of book/.
# Every chapter outside nbval's set (Makefile: NBVAL_NOTEBOOKS) must have an entry here.
# `make book` runs them at full size.
06_monte_carlo.ipynb:              # 2 seeds x class A x 2 levels, 120-s records: ~20 s
  n_seeds: 2
  classes: [A]
  noise_levels: [0.0, 0.3]
  duration_s: 120.0
  jobs: 2

07_parking_duration.ipynb:
  n_seeds: 2
  classes: [A]
  durations_s: [60, 240]
  noise_levels: [0.1]
  methods: [fdd, ssi]
  jobs: 1
08_drive_by.ipynb:                 # 1 traffic record per speed, 2 crossings
  n_seeds: 1
  n_crossings: 2
  jobs: 1
09_sensors.ipynb:
  n_seeds: 2
  classes: [A]
  durations_s: [60, 240]
  noise_levels: [0.1]
  methods: [fdd, ssi]
  jobs: 1
10_damage.ipynb:                   # 2 seeds per zone, class A
  n_seeds: 2
  classes: [A]
  jobs: 2
11_conclusions.ipynb:
  n_seeds: 2
  classes: [A]
  durations_s: [60, 240]
  noise_levels: [0.1]
  methods: [fdd, ssi]
  jobs: 1
