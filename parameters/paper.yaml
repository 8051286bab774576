# The paper's case: Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39.
# SI units throughout. Values marked ASSUMPTION are not given by the paper; the book
# (book/intro.md, "Assumptions") states why each was chosen.

bridge:                       # Table 1: simply supported Timoshenko beam
  length_m: 30.0
  second_moment_m4: 2.71
  area_m2: 7.30
  youngs_modulus_pa: 35.22e9
  density_kg_m3: 2548.5       # m = rho*A = 18604.05 kg/m
  shear_area_m2: 2.40
  poisson_ratio: 0.2          # ASSUMPTION: concrete; G = E / (2 (1 + nu)) = 14.675 GPa
  rotary_inertia: false       # ASSUMPTION: translational consistent mass only (reproduces Table 2)
  n_elements: 60              # Section 3.1
  damping_ratio: 0.01         # Section 3.1: Rayleigh damping, 1 % ...
  damping_modes: [1, 3]       # ... on modes 1 and 3
  contact_shape_functions: hermite  # Eq. (7), as the paper; or interdependent: the Timoshenko
                              #   element's own deflection functions (see book, chapter 4)

instrumented:                 # Table 3: vehicles at rest on the bridge (the sensors)
  positions_m: [7.5, 15.0, 22.5]   # L/4, L/2, 3L/4 (Section 3.1)
  body_mass_kg: 1500.0
  stiffness_n_m: 20.0e3
  damping_n_s_m: 3.0e3
  wheel_mass_kg: 50.0

traffic:                      # Table 4 and Section 3.1
  n_vehicles: 900
  classes:
    car:
      share: 0.5
      speed_m_s: [20.0, 30.0]
      body_mass_kg: [1000.0, 3000.0]
      stiffness_n_m: [15.0e3, 40.0e3]
      damping_n_s_m: [2.0e3, 5.0e3]
      mutual_distance_m: [20.0, 50.0]
      wheel_mass_kg: 50.0
    truck:
      share: 0.5
      speed_m_s: [15.0, 25.0]
      body_mass_kg: [5000.0, 20000.0]
      stiffness_n_m: [200.0e3, 500.0e3]
      damping_n_s_m: [5.0e3, 10.0e3]
      mutual_distance_m: [20.0, 50.0]
      wheel_mass_kg: 100.0

road:                         # Section 3.1: rigid segments before and after the bridge
  approach_length_m: null     # null: one span (= bridge.length_m)
  exit_length_m: null

roughness:                    # ISO 8608, Eqs. (33)-(35)
  iso_class: none             # none | A | B | ... | H ; the paper's ideal case has none
  n0_cycles_m: 0.1
  n_min_cycles_m: 0.011       # ASSUMPTION: ISO 8608 band, wavelengths 90.9 m ... 0.35 m
  n_max_cycles_m: 2.83
  n_harmonics: 1000           # ASSUMPTION: dn = 2.8e-3 cycle/m, period 355 m > road length
  grid_step_m: 0.005          # profile sampled for the time integration (linear interpolation)
  class_levels_m3:            # G_d(n0), geometric mean of each class; A-C are Table 5
    A: 16.0e-6
    B: 64.0e-6
    C: 256.0e-6
    D: 1024.0e-6
    E: 4096.0e-6
    F: 16384.0e-6
    G: 65536.0e-6
    H: 262144.0e-6

integration:                  # Section 3.1: generalized-alpha
  dt_s: 0.002
  alpha_m: 0.5
  alpha_f: 0.5
  duration_s: null            # null: until the last vehicle has left the exit segment
  gravity_m_s2: 9.81
  modes_of_interest: 3        # dt must give >= min_steps_per_period steps per period of these modes
  min_steps_per_period: 10

record:
  bridge_x_m: null            # bridge points recorded (displacement, acceleration); null: the sensor positions

seed: 2021
