"""What a scenario run returns: named traces, metrics, notes, acceptance results, extra plots."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vdc_compose.sim.closed_loop import Trace


@dataclass
class ScenarioResult:
    scenario: str
    variant: str
    runs: dict[str, Trace] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    acceptance: dict[str, bool] = field(default_factory=dict)  # expression -> holds (scenario files)
    # extra plots: file stem -> (y label, {run: (time, values)})
    series: dict[str, tuple[str, dict[str, tuple[np.ndarray, np.ndarray]]]] = field(default_factory=dict)
    # run name -> the controller it is, for the plots' legends
    legends: dict[str, str] = field(default_factory=dict)
