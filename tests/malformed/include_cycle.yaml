# MISTAKE: include cycle: parts/cycle_a.yaml includes parts/cycle_b.yaml, which includes
# parts/cycle_a.yaml again.
name: include_cycle
links:
  - include: parts/cycle_a.yaml
