# The inspector's questions (book chapters 7 "how long to park", 9 "which sensor", 11
# "conclusions"), vbi.inspection. SI units; key names carry the unit. Values marked ASSUMPTION
# are not from the paper (the chapters state them as assumptions).

params_file: paper.yaml             # the simulated case (relative to this file)
settings_file: identification.yaml  # FDD, detection, noise definition, matching
sensors_file: sensors.yaml          # sensor presets (vbi.sensor)

# Seeds: the first ones of the Monte Carlo chapter's list (chapter 6 draws seeds 1, 2, 3, ...),
# so a record is the same draw of traffic, roughness and noise in every chapter.
seeds:
  first: 1
  count: 20                         # >= 20 seeds per point (issue 9)
roughness_classes: [A, B, C]        # ISO 8608 classes of Table 5

duration:                           # chapter 7: prefixes [0, T) of each record at rest
  # 60 s up to the paper's ~1460 s; a duration longer than a record (1400-1470 s for 900
  # vehicles) takes the whole record, which is then grouped under the last nominal value.
  durations_s: [60, 120, 180, 240, 360, 480, 720, 1440]
  noise_levels: [0.1, 0.3]          # the paper's 10 % and 30 % (definition: identification.yaml)
  methods: [fdd, efdd, ssi]         # frequencies/shapes by FDD; damping by EFDD and SSI-cov
  modes: [I, II, III]               # all must be found ...
  detection_probability: 0.95       # ... with at least this probability over the seeds

sensor:                             # chapter 9
  presets: [smartphone_mems, industrial_mems, seismic_piezo]
  # Noise-density sweep: the base preset with only its density changed, to find the density
  # up to which each mode is still found. ASSUMPTION: the industrial MEMS as base (20 bits,
  # 250 Hz); the grid spans the seismic to the consumer class.
  density_base: industrial_mems
  densities_ug_rthz: [1, 3, 10, 30, 100, 300, 1000]
  equivalent_levels: [0.1, 0.2, 0.3]  # "p % noise" levels expressed as ug/sqrt(Hz)
  # A mode's band for the dynamic range: f_n (1 +- k zeta_n), zeta_n the coupled system's
  # damping (vbi.modal.reference_damping). ASSUMPTION: k = 3 half-power half-widths holds
  # ~80 % of a lightly damped mode's response power and little of its neighbours'.
  mode_band_halfwidths: 3.0

# Per-seed results (a few kB) are cached (.cache/vbi/montecarlo). The records come through the
# simulation cache: vehicle = the parked vehicles' channels only (~17 MB a record), the same
# entries chapter 6 keeps for seeds 1-20 (parameters/montecarlo.yaml), so each draw is simulated
# once for chapters 6, 7 and 9; all = with the bridge channels (~52 MB); none = in memory only.
keep_records: vehicle
