# Monte Carlo study of the identification (book chapter 6; vbi.montecarlo.load_study).
# Each (seed, road class) is simulated once (parameters/paper.yaml with that seed and class)
# and identified at every noise level, by both noise definitions and all three methods.
seeds:                           # the study's seed list, shared by chapters 6-11: first, first+1, ...
  first: 1
  count: 50                      # >= 50 independent draws of traffic, roughness and noise (issue 8)
book_seed: 2021                  # the single draw of chapters 4-5, placed in the distributions
classes: [A, B, C]               # ISO 8608 road classes (paper: A, B, C)
noise_levels: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]   # p (0.1 = 10 %): the paper's 0-30 % and beyond
definitions: [std, peak]         # what p is a fraction of (vbi.oma.noise.noise_sigma): the book's
                                 #   reading and the one that loses mode III earliest (chapter 5)
methods: [fdd, efdd, ssi]        # FDD frequencies/shapes; EFDD and SSI-cov also damping (their
                                 #   settings: parameters/identification.yaml, efdd.* and ssi.*)
confidence: 0.95                 # Wilson intervals of the detection rates
keep_records:                    # what the simulation cache (vbi.cache) keeps of each seed's record
  channels: vehicle              # the parked vehicles' channels only (3 x 714,000 samples, ~17 MB);
                                 #   none: simulate in memory; all: with the bridge channels (~52 MB)
  seeds: 20                      # ... for the first 20 seeds of each class: the draws that chapters 7
                                 #   and 9 analyse too (parameters/inspection.yaml), read back there
                                 #   instead of simulated again. ASSUMPTION: all 150 records (7.7 GB
                                 #   whole, 2.6 GB as vehicle channels) would not fit the cache's
                                 #   2 GB cap; 60 vehicle records take ~1 GB.
