# How long to park (book chapter 7): the record-duration study, one point per road class.
#   python -m vbi sweep parameters/grids/duration.yaml --jobs 2
# Paths are relative to the repository root. Seeds, durations, noise levels and methods come
# from parameters/inspection.yaml (None in the notebook's parameters cell); each point writes
# the detection/error summary of its class (vbi.duration.summarise) to `results_csv`.
notebook: book/07_parking_duration.ipynb
fixed:
  jobs: 1                 # one worker per point: vbi sweep --jobs runs the points in parallel
grid:
  classes: [[A], [B], [C]]
results: results.csv
out: sweeps/duration
