"""Sweeps: many variants x scenarios x perturbations on Dask distributed, results as Parquet."""

from vdc_compose.sweep.loader import SweepError, SweepPlan, load_sweep

__all__ = ["SweepError", "SweepPlan", "load_sweep"]
