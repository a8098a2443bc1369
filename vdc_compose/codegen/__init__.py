"""Emit the generated folder: CasADi kernels, rendered glue, manifest, atomic write."""
