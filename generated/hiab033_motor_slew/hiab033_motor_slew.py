"""Python wrapper of the generated hiab033_motor_slew controller (vdc-compose 0.1.0).

    from hiab033_motor_slew import load
    controller = load()
    outputs = controller.step(sensors={...}, references={...})

It compiles the C sources of this folder with the system C compiler on first use
(cached by content hash) and steps them through ctypes; see vdc_compose.Controller.
"""

from pathlib import Path

from vdc_compose.runtime import Controller

HERE = Path(__file__).resolve().parent


def load(real: str = "double") -> Controller:
    """A fresh hiab033_motor_slew controller instance with default parameters."""
    return Controller(HERE, real=real)
