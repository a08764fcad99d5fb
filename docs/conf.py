"""Sphinx configuration of the beam-flutter documentation.

Build from the repository root (warnings as errors, the gallery executed):
    .venv/bin/python -m sphinx -W --keep-going -b html docs docs/_build/html
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
from docutils import nodes
from docutils.transforms import Transform

matplotlib.use("agg")  # the gallery draws off screen

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # a build from a clone without an install still finds solver/

import solver  # noqa: E402

project = "beam-flutter"
author = "the beam-flutter developers"
copyright = "the beam-flutter developers, BSD 3-Clause"
version = release = solver.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "**/README.rst", "examples/**"]
templates_path = ["_templates"]

# Markdown pages (MyST): `page.md#heading` links resolve as on GitHub
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
myst_ref_domains = ["std", "py"]  # links resolve as documents, headings or Python names

# API reference: one page per public name of solver.__all__, from its numpydoc docstring
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"  # the numpydoc Parameters section says the types
numpydoc_show_class_members = False  # records list their fields in Attributes
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Gallery: docs/examples/<topic>/plot_*.py, executed at build time (a broken example fails it)
sphinx_gallery_conf = {
    "examples_dirs": ["examples"],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "matplotlib_animations": False,
    "reset_modules": ("matplotlib",),
    "capture_repr": (),
    "show_memory": False,
    "min_reported_time": 0,
}

html_theme = "pydata_sphinx_theme"
html_title = f"beam-flutter {release}"
html_static_path = []
html_theme_options = {
    "navbar_end": ["navbar-icon-links"],
    "header_links_before_dropdown": 4,
    "secondary_sidebar_items": ["page-toc"],
    "show_toc_level": 2,
    "navigation_with_keys": False,
}
html_show_sourcelink = False
html_sidebars = {"*": []}  # the top-level pages use the full width; API and gallery pages keep theirs


class _PlainHelpText(Transform):
    """The command line's help strings are plain text for a terminal and write |c| for the
    absolute value of the gain; reST reads that as a substitution reference. Where the page
    defines no such substitution, the reference stands for itself (before docutils' own
    Substitutions transform, priority 220, would call it undefined)."""

    default_priority = 219
    NAMES = ("c",)

    def apply(self):
        for ref in list(self.document.findall(nodes.substitution_reference)):
            if ref["refname"] in self.NAMES and ref["refname"] not in self.document.substitution_defs:
                ref.replace_self(nodes.Text(f"|{ref['refname']}|"))


def setup(app):
    app.add_transform(_PlainHelpText)
