"""Sphinx configuration of the boxpush book (``make html``; ``make docs-check`` builds it with -W).

The pages are the executed notebooks as committed (``nb_execution_mode = "off"``: the book
never runs an experiment), ``decisions.md``, the references and the API reference built
from the docstrings. ``docs/notebooks`` is a link to ``../notebooks``.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the boxpush of this checkout, installed or not

import boxpush  # noqa: E402

project = "boxpush"
author = "boxpush contributors"
copyright = "the boxpush contributors, MIT licence"
release = boxpush.__version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinxcontrib.bibtex",
]
root_doc = "index"
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "notebooks/*.py", "make_frame.py"]
# .rst first: autosummary writes .rst
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

# --- notebooks: rendered as committed, never executed
nb_execution_mode = "off"
nb_output_stderr = "remove"
nb_render_markdown_format = "myst"  # Markdown outputs (notebook 08 shows decisions.md) with tables and roles
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # notebooks start at "# 01 ..." and use ### freely

# --- bibliography
bibtex_bibfiles = ["references.bib"]
bibtex_default_style = "plain"
bibtex_reference_style = "author_year"

# --- API reference from the docstrings
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True,
                           "ignore-module-all": True}  # the package page lists modules, not re-exports
autodoc_typehints = "description"
autodoc_member_order = "bysource"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
default_role = "code"  # the docstrings write `name` for code

# --- theme
html_theme = "sphinx_book_theme"
html_title = "boxpush: single-agent Q vs. Team Q, reproduced"
html_static_path = ["_static"]
html_css_files = ["custom.css"]  # tables and outputs scroll or wrap, never cut (decisions: "The book")
html_theme_options = {"show_toc_level": 2, "use_download_button": True}
html_last_updated_fmt = None


def _image_alt_from_outputs():
    """MyST-NB takes an image's alt text from cell metadata only; the notebooks store it in
    the output's metadata (``IPython.display.Image(alt=...)``, see `boxpush.figures.publish`).
    Copy it across so that every figure of the book has its text alternative."""
    from myst_nb.core.render import NbElementRenderer

    render = NbElementRenderer.render_image
    if getattr(render, "_boxpush_alt", False):
        return

    def render_image(self, data):
        nodes = render(self, data)
        alt = data.output_metadata.get(data.mime_type, {}).get("alt")
        for node in nodes:
            if alt and not node.get("alt"):
                node["alt"] = str(alt)
        return nodes

    render_image._boxpush_alt = True
    NbElementRenderer.render_image = render_image


_image_alt_from_outputs()
