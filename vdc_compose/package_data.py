"""Where the package's data lies: the templates and the module library.

In a wheel they are the package's own folders ``vdc_compose/_templates`` and
``vdc_compose/_modules``; in a source checkout (editable install, ``PYTHONPATH``) they are
the checkout's ``templates/`` and ``variants/modules/``, beside the package.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

PACKAGE_PREFIX = "vdc:"  # include: vdc:modules/links/... names a part of the shipped library
_CHECKOUT = Path(__file__).resolve().parents[1]


def _locate(packaged: str, in_checkout: str) -> Path:
    installed = resources.files("vdc_compose") / packaged
    if installed.is_dir():
        return Path(str(installed))
    return _CHECKOUT / in_checkout


def templates_dir() -> Path:
    """The folder of the Jinja2 templates (``*.j2``)."""
    return _locate("_templates", "templates")


def scenarios_dir() -> Path:
    """The shipped scenario files (``simulate --scenario NAME``)."""
    return _locate("_scenarios", "scenarios")


def modules_dir() -> Path:
    """The shipped module library, the folder that ``vdc:modules/`` names."""
    return _locate("_modules", "variants/modules")
