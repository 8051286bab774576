# Drive-by (book chapter 8): the traffic comparison (K crossings against one parked record of
# the same total time, at every speed of parameters/driveby.yaml) per ISO 8608 road class of
# the traffic runs.
#   python -m vbi sweep parameters/grids/driveby.yaml --jobs 1
# Paths are relative to the repository root.  Each point writes its comparison rows (speed,
# method, records, total_s, mean, std and largest error of mode I) to `results_csv`.
notebook: book/08_drive_by.ipynb
base: parameters/paper.yaml
fixed:
  study_file: ../parameters/driveby.yaml
  n_crossings: 20
  n_seeds: 4
  jobs: 1
grid:
  traffic_roughness: [A, B, C]
results: results.csv
out: sweeps/driveby
