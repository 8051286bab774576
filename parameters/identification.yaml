# Output-only identification settings (vbi.oma.settings.Settings). SI units; key names carry the unit.
# The two detection thresholds are derived, not chosen: from the statistics of the Welch
# estimate (prominence) and from the distribution of MAC between random vectors (coherence),
# at the false-alarm probability below; the floor window is argued from modal bandwidths.
# Nothing here was set by looking at the paper's Table 6. Derivations: Notes of
# vbi.oma.detection.detection_thresholds and vbi.oma.detection.detect (book, chapter 4).

noise:                          # measurement noise added to each channel (Section 3.2)
  levels: [0.0, 0.1, 0.2, 0.3]  # p: the paper's 0 %, 10 %, 20 %, 30 %
  definition: std               # ASSUMPTION (the paper does not define p): sigma_noise = p * std(clean channel).
                                #   Alternatives: rms (p * sqrt(mean(x^2))), peak (p * max|x|), common (the
                                #   same sigma in every channel, p * RMS over the channels of their std:
                                #   the total noise power of std, spread equally over the channels).

fdd:                            # Frequency Domain Decomposition (Section 3.1)
  resolution_hz: 0.06           # paper: 0.06 Hz; nperseg = round(fs / resolution_hz) (8333 at 500 Hz)
  window: hann                  # paper: Hanning window (periodic Hann, as scipy.signal.welch uses)
  overlap: 0.5                  # paper: 50 % overlap
  detrend: constant             # segment mean removed (scipy.signal.csd default); or "none"

detection:
  # Family-wise false-alarm probability of each test over the searched band (Bonferroni:
  # alpha / n_lines per line). A conventional 1 % level; with both tests required, the
  # probability that noise alone gives a detection is below this.
  # Resulting thresholds for a 1460-s record (730,000 x 3 at 500 Hz, 0.06 Hz: K = 174
  # segments, nu = 329.8, 4161 lines): s1 > 1.400 x floor, and coherence MAC > 0.961
  # (seed 2021 gives 1413 s: K = 168, nu = 318.4, s1 > 1.408 x floor).
  # Measured on pure white noise (tests): <= ~1 false peak per 100 records.
  false_alarm_probability: 0.01
  # Local floor = median of s1 over +- max(rel * f, min_lines * df) around the candidate.
  # rel: a mode of damping ratio zeta occupies a band ~ 2 zeta f (constant in relative terms);
  # +-25 % of f is > 10 half-power bandwidths for zeta <= 2 % (bridges: ~1 %, paper: 1 %), so a
  # weak mode elevates only a small fraction of the window and the median stays at the background.
  floor_halfwidth_relative: 0.25
  # min_lines: >= 33 lines in the window, so the median's own scatter (~1.25 sigma / sqrt(n_eff),
  # n_eff ~ n / 2 for Hann-correlated neighbours) is < 1/3 of one line's scatter sigma.
  floor_halfwidth_min_lines: 16
  # Lag (lines) at which the modal-coherence MAC is taken. null: the smallest lag at which the
  # Welch estimates of the window are uncorrelated (spectral correlation^2 < 0.01): 3 for Hann.
  coherence_lag_lines: null
  band_hz: [null, null]         # searched band [low, high]; null: from the first to the last line
                                #   for which the coherence lag fits (lag..n_lines-1-lag)

shape:
  # Sign convention (checked against all three Table 7 modes): the component at the largest
  # sensor position among those with |phi| >= sign_min_fraction * max|phi| is positive
  # (I: [0.71, 1, 0.71], II: [-1, 0, 1], III: [0.71, -1, 0.71]). Components below a quarter of
  # the maximum count as near-nodal (their sign is noise); 0.25 leaves a degraded outer
  # component (e.g. III as [-0.44, 1, -0.38]) in the rule, so its sign follows the outer sensors.
  sign_min_fraction: 0.25

# Characterisation of the parked instrumented vehicle (Section 3.2), the "rest test": its own
# record is analysed with the fdd settings above, but its peak and half-power band are read
# from the spectrum directly (maximum, outermost -3 dB crossings, adjacent lines averaged
# over at most a quarter of the band at fine resolutions), not with the detection rule,
# whose floor window is sized for lightly damped bridge modes. Notes of
# vbi.oma.rest_test.vehicle_band.
vehicle:
  excitation: ground_acceleration  # white-noise ground acceleration under the wheel (rigid ground),
                                   #   the same base-excitation path as on the bridge; or body_force
  duration_s: null              # null: the bridge record's duration (same number of averages)

matching:                       # presentation only: detection never uses the reference modes
  n_reference_modes: 3          # bare-beam modes (vbi.beam) used as Mode I, II, III
  relative_tolerance: 0.05      # a detected peak is "Mode n" if |f - f_n| <= 5 % f_n (the integrator's
                                #   period elongation lowers mode III by 1.3 % at dt = 2 ms; the
                                #   parked wheels by 0.02 %: book, chapter 4)

# Enhanced FDD (vbi.oma.efdd): damping of each detected peak from its SDOF bell (Notes of the module).
efdd:
  # Own line spacing: the decay fit must reach |r| = 0.2 within the usable lags (0.244 N for Hann),
  # i.e. resolution <= 0.95 zeta f; 0.06 Hz fails this for mode I (zeta f = 0.041 Hz). 0.02 Hz
  # (N = 50 s) holds for mode I down to zeta = 0.54 %. One extra FDD per noise level.
  resolution_hz: 0.02
  mac_threshold: 0.8            # bell: lines whose u1 has MAC >= 0.8 with the peak's (Brincker et al. 2001)
  min_level: 0.01               # ... and s1 >= 1 % of the peak (+-10 half-power half-widths of a Lorentzian)
  amplitude_range: [0.9, 0.2]   # extrema fitted: from |r| <= 0.9 to the last before |r| < 0.2
  correct_window: true          # divide the correlation by the Hann lag window (removes its damping bias)
  min_bell_halfwidths: 3.0      # the bell must reach +-3 zeta f (80 % of the bell's power), else no estimate

# Covariance-driven SSI (vbi.oma.ssi, vbi.oma.stabilisation): Notes of those modules.
ssi:
  decimation: 5                 # 500 Hz -> 100 Hz (FIR, zero phase); pass band to 40 Hz holds modes I-III
  block_rows: 40                # lags up to 0.79 s at 100 Hz: > 3 periods of mode I
  min_order: 2
  max_order: 80                 # <= channels x (block_rows - 1) = 117
  order_step: 2
  frequency_tol: 0.01           # stable: |df|/f < 1 %,
  damping_tol: 0.05             #   |dzeta|/zeta < 5 % (damping scatters ~10x more than frequency),
  mac_min: 0.98                 #   MAC > 0.98 with the previous order's nearest pole (Peeters & De Roeck)
  max_damping: 0.2              # physical poles: 0 < zeta < 20 %
  cluster_distance: 0.02        # clustering cut: 1 % in frequency plus MAC 0.99
  min_cluster_fraction: 0.4     # a mode has stable poles at >= 40 % of the orders (spurious: <= 21 %)
