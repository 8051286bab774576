# Why not drive-by? The study of book chapter 8 (vbi.driveby_study.load_spec).
# The instrumented vehicle of parameters/paper.yaml (Table 3: 1500 kg, 20 kN/m, 3 kN s/m,
# 50 kg wheel) drives across the bridge (the `drive_by` section of a parameter set).
speeds_m_s: [5.0, 10.0, 15.0, 20.0]   # issue 9: 5-20 m/s; one crossing alone at each speed, and
                                      #   the traffic runs at each speed
alone_roughness: [none, A]            # the alone crossings on a smooth road and on class A
traffic:                              # many crossings in the paper's random traffic (Table 4)
  n_crossings: 20                     # crossings per record
  interval_s: 30.0                    # ASSUMPTION: one crossing every 30 s (a loop back and forth)
  roughness_class: A                  # ISO 8608 class of the traffic runs
  n_seeds: 4                          # records per speed: the first n seeds of the Monte Carlo list
window: hann                          # taper of each on-bridge segment (scipy.signal.get_window)
nfft: 65536                           # zero-padded FFT length of a spectrum (display grid only)
mode_band_hz: [3.0, 5.0]              # where mode I's peak is sought (bare beam: 3.90 Hz)
contact_max_hz: 20.0                  # ASSUMPTION: the back-calculated contact-point response is cut
                                      #   off above 20 Hz (its transfer grows with frequency)
