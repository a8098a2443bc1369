"""vdc-compose: verified Virtual Decomposition Control for hydraulic manipulators."""

__version__ = "0.1.0"

__all__ = ["Controller", "__version__"]


def __getattr__(name: str):
    # Imported lazily so `import vdc_compose` stays cheap (no CasADi, no compiler).
    if name == "Controller":
        from vdc_compose.runtime import Controller

        return Controller
    raise AttributeError(name)
