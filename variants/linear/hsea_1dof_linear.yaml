# The HSEA rig of hsea_1dof with the P-V linear full-state feedback and position-based
# impedance controller (P-V eqs. 13, 17-23) instead of VDC. No stability certificate:
# compose writes it with a proof.md that says so. Kept out of variants/*.yaml, whose
# variants are all certified.
include: ../hsea_1dof.yaml
name: hsea_1dof_linear
description: 1-DOF hydraulic series elastic actuator, P-V linear state feedback + PBIC (no certificate)
controller: linear
