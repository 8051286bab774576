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
methods: [fdd, efdd, ssi]        # FDD frequencies/shapes; EFDD and SSI-cov also damping
efdd_resolution_hz: 0.02         # EFDD's own line spacing (vbi.oma.efdd: 0.06 Hz is too coarse
                                 #   for mode I's bell, resolution <= 0.95 zeta f)
confidence: 0.95                 # Wilson intervals of the detection rates
cache_records: false             # ASSUMPTION: a record (3 x 3 channels x 714,000 samples) is ~51 MB;
                                 #   150 of them (7.7 GB) do not fit the simulation cache (2 GB cap),
                                 #   so each seed is simulated in memory and fully analysed in one
                                 #   pass; only the per-seed result rows (~30 kB) are cached.
