"""Sphinx configuration of the vdc-compose documentation (MyST Markdown, furo theme).

The CLI and variant-format references are generated from the typer app and the pydantic
schema when the docs are built (``_ext/vdc_reference.py``), so they cannot go stale.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "vdc-compose"
author = "vdc-compose developers"
extensions = ["myst_parser", "vdc_reference"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
html_title = "vdc-compose"
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence"]
