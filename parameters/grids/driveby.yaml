# Drive-by (book chapter 8): the traffic comparison (K crossings against one parked record of
# the same total time) at each inspection speed of issue 9 (5-20 m/s).
#   python -m vbi sweep parameters/grids/driveby.yaml --jobs 1
# Paths are relative to the repository root.  Each point writes its comparison rows (seed,
# method, n_crossings, total_s, frequency_hz of mode I) to `results_csv`.
notebook: book/08_drive_by.ipynb
base: parameters/paper.yaml
fixed:
  study_file: ../parameters/driveby.yaml
  n_crossings: 20
  n_seeds: 4
grid:
  traffic_speed_m_s: [5.0, 10.0, 15.0, 20.0]
results: results.csv
out: sweeps/driveby
