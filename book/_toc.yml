# Table of contents (https://jupyterbook.org/en/stable/structure/toc.html).
# Only files listed here are built (only_build_toc_files: true).
format: jb-book
root: intro
chapters:
  - file: 00_model
  - file: 01_bridge_model
  - file: 02_traffic
  - file: 03_roughness
  - file: 04_identification_ideal
  - file: 05_noise_sweep
  - file: 06_monte_carlo
  - file: 07_parking_duration
  - file: 08_drive_by
  - file: 09_sensors
  - file: 10_damage
  - file: 11_conclusions
  - file: api
