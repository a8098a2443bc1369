"""Run generated controllers: compile with the system C compiler, step through ctypes."""

from vdc_compose.runtime.controller import CompileError, Controller, GeneratedFolderError

__all__ = ["CompileError", "Controller", "GeneratedFolderError"]
