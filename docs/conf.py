"""Sphinx configuration of avubench's documentation site.

Build it with ``python -m sphinx -W -b html docs docs/_build/html`` (``pip install -e '.[docs]'``
first). The Markdown chapters are read by myst-parser, the API pages come from the numpydoc
docstrings (autodoc, autosummary), and the gallery under ``examples/`` (the repository's top level)
is executed by sphinx-gallery at build time, so that every figure and printout comes from the code
as it is. Blocks of command output in the chapters are rewritten by ``docs/regen.py``; the build
checks them (``regen_check`` below) and, under ``-W``, fails on a stale one.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")  # the gallery draws off screen, on any machine

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # regen.py, beside this file

from regen import stale_blocks  # noqa: E402

import avubench  # noqa: E402

project = "avubench"
author = "avubench"
copyright = "avubench"
release = avubench.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "auto_examples/*.ipynb", "auto_examples/*.zip"]
# The chapters' plain ``` blocks are printouts and diagrams, not Python: no highlighting guessed.
highlight_language = "none"

# Markdown: headings get anchors (RENDER.md links to its own sections), $…$ stays text.
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence"]

# API pages: autosummary writes one page per name (docs/generated/, not committed).
autosummary_generate = True
templates_path = ["_templates"]
autodoc_typehints = "none"  # the numpydoc Parameters sections say the types, with units
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# The gallery: examples/plot_*.py, run at build time; a failing example fails the build.
sphinx_gallery_conf = {
    "examples_dirs": [str(HERE.parent / "examples")],
    "gallery_dirs": [str(HERE / "auto_examples")],
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "capture_repr": ("_repr_html_", "__repr__"),
    "min_reported_time": 1,
}

html_theme = "pydata_sphinx_theme"
html_title = f"avubench {release}"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_static_path: list[str] = []
html_show_sourcelink = False


#: ``|Δα|``, ``|mean|``: an absolute value in a docstring, not a reStructuredText substitution.
ABSOLUTE = re.compile(r"(?<![\\`|])\|(?=[^\s|`])([^|`\n]*?[^\s|`\\])\|(?![`|_])")
LITERAL = re.compile(r"(``.*?``)")


def absolute_values(
    app: object, what: str, name: str, obj: object, options: object, lines: list[str]
) -> None:
    """Escape the bars of absolute values in the docstrings, outside ````literals````."""
    for i, line in enumerate(lines):
        if line.lstrip().startswith(("|", "+")):  # a line block or a grid table
            continue
        parts = LITERAL.split(line)
        lines[i] = "".join(p if k % 2 else ABSOLUTE.sub(r"\|\1\|", p) for k, p in enumerate(parts))


def regen_check(app: object) -> None:
    """Warn (an error under ``-W``) for each regenerated block whose command now prints otherwise."""
    from sphinx.util import logging

    log = logging.getLogger(__name__)
    for where, command in stale_blocks(HERE):
        log.warning("%s: the block of `%s` is stale; run `python docs/regen.py`", where, command)


def setup(app: object) -> None:
    app.connect("builder-inited", regen_check)
    app.connect("autodoc-process-docstring", absolute_values)
