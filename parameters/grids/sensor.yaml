# Which sensor (book chapter 9): the sensor study, one point per road class.
#   python -m vbi sweep parameters/grids/sensor.yaml --jobs 2
# Paths are relative to the repository root. Seeds, sensor presets and the noise-density grid
# come from parameters/inspection.yaml; each point writes its sensor rows
# (vbi.sensor_study.SensorRow: presets, then the density family) to `results_csv`. The
# per-seed results are shared with chapter 7 (same items, vbi.inspection.run's cache).
notebook: book/09_sensors.ipynb
fixed:
  jobs: 1                 # one worker per point: vbi sweep --jobs runs the points in parallel
grid:
  classes: [[A], [B], [C]]
results: results.csv
out: sweeps/sensor
