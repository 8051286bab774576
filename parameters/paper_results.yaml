# Published results of Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39,
# transcribed as data (Tables 2, 6 and 7). Frequencies in Hz, positions in m, mode shapes
# normalised to unit maximum absolute value as printed. `null` = "undetected" in the paper;
# the `detected` lists carry the same information as flags.

source: "Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39"

table2:                         # natural frequencies of the simply supported beam
  frequencies_hz:
    I: 3.90
    II: 14.95
    III: 31.61

table6:                         # identified natural frequencies
  conditions: {roughness: A}    # Class A road profile, noise added afterwards
  fdd_resolution_hz: 0.06       # Section 3.1
  noise_levels: [0.0, 0.1, 0.2, 0.3]
  modes:
    I:
      theoretical_hz: 3.90
      identified_hz: [3.90, 3.90, 3.90, 3.90]
      detected: [true, true, true, true]
    II:
      theoretical_hz: 14.95
      identified_hz: [14.88, 14.88, 14.88, 14.88]
      detected: [true, true, true, true]
    III:
      theoretical_hz: 31.61
      identified_hz: [31.14, 31.14, 31.14, null]
      detected: [true, true, true, false]

table7:                         # normalised modal displacements at the instrumented vehicles
  conditions: {roughness: A}
  positions_m: [7.5, 15.0, 22.5]
  noise_levels: [0.0, 0.1, 0.2, 0.3]
  modes:
    I:
      theoretical: [0.71, 1.00, 0.71]
      identified:
        - [0.71, 1.00, 0.71]
        - [0.71, 1.00, 0.71]
        - [0.71, 1.00, 0.71]
        - [0.71, 1.00, 0.71]
      detected: [true, true, true, true]
    II:
      theoretical: [-1.00, 0.00, 1.00]
      identified:
        - [-1.00, 0.00, 1.00]
        - [-0.99, 0.01, 1.00]
        - [-0.97, 0.02, 1.00]
        - [-0.96, 0.03, 1.00]
      detected: [true, true, true, true]
    III:
      theoretical: [0.71, -1.00, 0.71]
      identified:
        - [0.71, -1.00, 0.70]
        - [0.71, -1.00, 0.70]
        - [0.70, -1.00, 0.69]
        - null
      detected: [true, true, true, false]
