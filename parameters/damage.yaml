# Would it see damage? The periodic-inspection study of book chapter 10 (vbi.damage_study.load_spec).
# A baseline test of the intact bridge and a later test of the damaged one, each a full
# parked record (parameters/paper.yaml) identified as in the Monte Carlo study
# (vbi.montecarlo_study.seed_study on the seeds of parameters/montecarlo.yaml).
zones:                          # issue 9, item 4: 3 m long zones (bridge.damage items, no factor)
  midspan: {from_m: 13.5, to_m: 16.5}
  support: {from_m: 0.0, to_m: 3.0}   # at the left support (the beam is symmetric)
later_factor: 0.8               # ASSUMPTION: stiffness factor of the simulated later test (20 % loss
                                #   of E I and G A_s in the zone), to check the model's shifts
model_factors:                  # the finite-element frequency shifts are computed on this grid
  lowest: 0.05
  step: 0.005
n_seeds: 12                     # ASSUMPTION: baseline tests = the first n seeds of the Monte Carlo
                                #   list (the same draws as chapter 6); later tests = the next n seeds
                                #   (independent traffic, roughness and noise); 3 n simulations
classes: [A]                    # road classes of the study (chapter 6 has A, B, C)
noise_levels: [0.0, 0.1, 0.2, 0.3]  # p (0.1 = 10 %) at which every test is identified: the paper's
                                #   range (a subset of chapter 6's, to build in <= 5 min)
definition: std                 # noise definition (vbi.oma.noise.noise_sigma)
methods: [efdd, ssi]            # identification methods (FDD frequencies sit on the spectral lines)
report_noise_levels: [0.1, 0.3] # the paper's 10 % and 30 % (the table; among noise_levels)
false_alarm: 0.05               # two-sided probability that two tests of the intact bridge differ
                                #   by more than the threshold
detection_probability: 0.95     # required probability that a damaged bridge exceeds it
