# Table of contents (https://jupyterbook.org/en/stable/structure/toc.html).
# Only files listed here are built (only_build_toc_files: true).
# Planned chapters, added by the lead when the notebooks exist:
#   - file: 02_traffic                  random two-class traffic (Table 4)
#   - file: 03_roughness                ISO 8608 road profiles (Eqs. 33-35, Table 5)
#   - file: 04_identification_ideal     FDD without roughness or noise (Figures 2-4)
#   - file: 05_noise_sweep              roughness classes x noise levels (Tables 6-7)
format: jb-book
root: intro
chapters:
  - file: 01_bridge_model
  - file: 02_traffic
  - file: 03_roughness
