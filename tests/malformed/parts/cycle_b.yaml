# Helper for include_cycle.yaml: second half of an include cycle.
include: cycle_a.yaml
parent: base
