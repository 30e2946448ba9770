# Table of contents (sphinx-external-toc, Jupyter Book 1.x "jb-book" format).
format: jb-book
root: intro
chapters:
  - file: 01_plant
  - file: 02_augmentation
  - file: 03_markov_theorem
  - file: 04_designs
  - file: 05_deterministic
  - file: 06_stochastic
  - file: 07_simulations
  - file: 08_ledger
  - file: 10_forensics
  - file: 11_design_space
  - file: 12_montecarlo
  - file: 14_engine
  - file: 13_performance
  - file: 15_numerics
  - file: 09_reproducibility
