# Damage detectability (book chapter 10) per ISO 8608 road class: baseline and later tests
# on 3 m zones at midspan and at a support (parameters/damage.yaml).
#   python -m vbi sweep parameters/grids/damage.yaml --jobs 1
# Paths are relative to the repository root.  Each point writes its detectability table
# (zone, class, noise level, method, mode, scatter, smallest detectable loss, ...) to
# `results_csv`.  The chapter fans out its own seeds (`jobs` worker processes).
notebook: book/10_damage.ipynb
base: parameters/paper.yaml
fixed:
  study_file: ../parameters/damage.yaml
  n_seeds: 12
  jobs: 2
grid:
  classes: [[A], [B], [C]]
results: results.csv
out: sweeps/damage
