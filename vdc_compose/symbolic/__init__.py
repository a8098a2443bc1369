"""Symbolic building blocks in CasADi SX: spatial algebra and the rigid-body regressor."""
