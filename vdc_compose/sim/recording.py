"""Raw controller inputs and outputs of a closed-loop run, tick by tick (for the C test bench).

Inside ``with record_first_controller(ticks) as recording:`` the first generated
controller a scenario puts in its loop (``VdcLoopController``) is stepped through a
recorder that keeps, per step, the sensor and reference values exactly as the C code
received them and every output it returned, together with the parameters it ran with.
Once ``ticks`` steps are recorded the recorder stops the scenario (``RecordingComplete``,
caught by the context manager), so a long scenario costs only the recorded ticks.
"""

from __future__ import annotations

import contextvars
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field

_ACTIVE: contextvars.ContextVar[ControllerRecording | None] = contextvars.ContextVar("recording", default=None)


class RecordingComplete(Exception):
    """Raised from inside the loop once the requested ticks are recorded."""


@dataclass
class ControllerRecording:
    """What one controller saw and answered, in manifest signal order."""

    ticks: int
    sensor_names: list[str] = field(default_factory=list)
    reference_names: list[str] = field(default_factory=list)
    output_names: list[str] = field(default_factory=list)
    parameters: dict[str, list[float]] = field(default_factory=dict)  # manifest name -> values
    sensors: list[list[float]] = field(default_factory=list)
    references: list[list[float]] = field(default_factory=list)
    outputs: list[list[float]] = field(default_factory=list)
    status: list[int] = field(default_factory=list)
    attached: bool = False

    @property
    def recorded(self) -> int:
        return len(self.status)


class RecordingController:
    """Stands in for a ``Controller``: steps it and appends what went in and came out."""

    def __init__(self, controller, recording: ControllerRecording):
        self._controller = controller
        self._recording = recording

    def __getattr__(self, name: str):
        return getattr(self._controller, name)

    def step(self, sensors: Mapping[str, float], references: Mapping[str, float]) -> dict:
        rec, controller = self._recording, self._controller
        if rec.recorded >= rec.ticks:
            raise RecordingComplete
        if rec.recorded == 0:  # parameters as the run uses them (after the scenario's changes and reset)
            rec.sensor_names = list(controller.sensor_names)
            rec.reference_names = list(controller.reference_names)
            rec.output_names = list(controller.output_names)
            rec.parameters = {p["name"]: [float(v) for v in _values(controller.get_param(p["name"]))]
                              for p in controller.manifest["parameters"]}  # fmt: skip
        out = controller.step(sensors, references)
        # the values as the C code received them: float() is what Controller.step stores
        rec.sensors.append([float(sensors[n]) for n in rec.sensor_names])
        rec.references.append([float(references[n]) for n in rec.reference_names])
        rec.outputs.append([float(out[n]) for n in rec.output_names])
        rec.status.append(int(out["status"]))
        return out


def _values(value) -> list[float]:
    return list(value) if hasattr(value, "__len__") else [value]


def recorded(controller):
    """The hook for the loop: ``controller`` itself, or its recorder when a recording waits."""
    recording = _ACTIVE.get()
    if recording is None or recording.attached:
        return controller
    recording.attached = True
    return RecordingController(controller, recording)


@contextmanager
def record_first_controller(ticks: int) -> Iterator[ControllerRecording]:
    """Record the first ``ticks`` steps of the first generated controller built in the block."""
    if ticks < 1:
        raise ValueError("ticks must be at least 1")
    recording = ControllerRecording(ticks)
    token = _ACTIVE.set(recording)
    try:
        yield recording
    except RecordingComplete:
        pass
    finally:
        _ACTIVE.reset(token)
