# Helper for include_cycle.yaml: first half of an include cycle.
include: cycle_b.yaml
name: column
