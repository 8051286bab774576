# Monte Carlo study of chapter 6, one road class per point (each point: the study's seeds x every
# noise level, both noise definitions, FDD, EFDD and SSI-cov; parameters/montecarlo.yaml).
#   python -m vbi sweep parameters/grids/montecarlo.yaml --jobs 2
# Each point fans out over one process (jobs: 1) since the sweep already runs points in parallel;
# the per-seed results land in the same cache (vbi.montecarlo) the book build uses.
# Paths are relative to the repository root.  Each point writes all its rows
# (vbi.montecarlo_study.COLUMNS) to `results_csv`.
notebook: book/06_monte_carlo.ipynb
base: parameters/paper.yaml          # injected as the notebook parameter `params_file`
fixed:
  n_seeds: 50
  jobs: 1
grid:
  classes: [[A], [B], [C]]
results: results.csv
out: sweeps/montecarlo
