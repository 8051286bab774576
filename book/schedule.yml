# Order and parallelism of the chapters' execution in `make book` (book/run_chapters.py).
#
# Jupyter Book executes the notebooks one after the other while it reads them.  The chapters
# of the first phase run on one core each (their simulations and spectra are single-threaded),
# so run_chapters.py executes them side by side first, `jobs` at a time (at most the usable
# cores), and stores the outputs in the jupyter cache the build then reads (execute_notebooks:
# cache).  The later phases run chapters 6, 7 and 10 one at a time: they fan their seeds out
# over every core themselves; 7, 9 and 10 read the records chapter 6 keeps, and chapter 11
# reads the summaries of 7-10.  Chapter 9 (single-core, mostly reading chapter 7's cached
# results) runs beside chapter 10, whose finite-element curves and figures after its pool use
# one core, rather than alone after it.  Within a phase the longest chapters start first.
# A notebook of the table of contents that is not listed here is executed by the build itself.
phases:
  - jobs: 2
    notebooks: [08_drive_by, 05_noise_sweep, 00_model, 04_identification_ideal, 03_roughness,
                02_traffic, 01_bridge_model]
  - jobs: 1
    notebooks: [06_monte_carlo, 07_parking_duration]
  - jobs: 2
    notebooks: [10_damage, 09_sensors]
  - jobs: 1
    notebooks: [11_conclusions]
