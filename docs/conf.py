"""Sphinx configuration of the ppfctl documentation.

Build (from the repository root)::

    python -m pip install ".[docs]"
    python -m sphinx -W --keep-going -b html docs docs/_build/html

The build is warning-free by construction (``-W`` turns warnings into errors)
and works offline. Decisions recorded here:

* **Source tree, not the installed copy.** The repository root goes first on
  ``sys.path``, so autodoc, the gallery and the CLI reference document the
  checkout being built.
* **Intersphinx offline** (``PPFCTL_INTERSPHINX``):

  - ``local`` (default): a project is linked only when its inventory file
    ``docs/_intersphinx/<name>.inv`` exists (see the README there for how to
    fetch one on a machine with network access); no network access is tried.
    With no inventory files the build links nothing external and still passes.
  - ``online``: the inventories are fetched from the projects' sites (use on
    a machine with network access, e.g. to publish the docs).
  - ``off``: no intersphinx at all.

* **Nitpicky** cross-references: every unresolved ``ppfctl`` reference is a
  warning, hence an error. References into a project whose inventory is not
  loaded (``control.NonlinearIOSystem``, ``numpy.ndarray``, ``float``, ...)
  cannot be resolved offline; they are listed in ``nitpick_ignore_regex`` for
  exactly those projects and render as plain text. This is the only
  deliberate suppression.
* **MathJax ships with the build** (``sphinx-mathjax-offline``, a PyPI
  package of MathJax 3): ``sphinx.ext.mathjax`` loads
  ``_static/mathjax/tex-chtml.js`` from the built site, never a CDN, so the
  formulas render in a browser without network access (checked in headless
  Chromium by ``tests/test_docs_browser.py``).
* **Gallery**: every ``examples/plot_*.py`` is executed at build time
  (sphinx-gallery, output in ``docs/auto_examples``, git-ignored); an
  exception in an example fails the build.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))

import ppfctl  # noqa: E402  (after the path set-up)

# -- Project -----------------------------------------------------------------
project = "ppfctl"
author = "the ppfctl developers"
copyright = "the ppfctl developers, BSD-3-Clause"
release = ppfctl.__version__
version = release

# -- Extensions --------------------------------------------------------------
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax copied into _static/mathjax (no CDN)
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "cliref",          # docs/_ext/cliref.py: CLI reference from build_parser()
    "apipages",        # docs/_ext/apipages.py: one API page per public module
    "optionaltoc",     # docs/_ext/optionaltoc.py: toctree of pages other work adds
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_intersphinx", "**.ipynb_checkpoints",
                    "auto_examples/*.md5", "auto_examples/*.py",
                    "auto_examples/*.ipynb", "auto_examples/*.zip",
                    "auto_examples/*.json"]

# -- HTML --------------------------------------------------------------------
html_theme = "furo"
html_title = f"ppfctl {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

# -- autodoc / autosummary / numpydoc ----------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autosummary_ignore_module_all = False    # a module's public names are its __all__
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
autoclass_content = "class"

# The API pages (docs/api/, git-ignored) are written at build time by
# docs/_ext/apipages.py from ppfctl.__all__ and each public module's __all__;
# autosummary's own recursive stubs cannot be used, because the package's
# functions ppfctl.simulate and ppfctl.sweep shadow the modules of those names.

numpydoc_show_class_members = False      # autosummary lists the members
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False          # types stay text (offline-safe)
numpydoc_validation_checks: set[str] = set()

# -- MyST --------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# -- Math --------------------------------------------------------------------
math_number_all = False
# Relative to _static/: the copy sphinx-mathjax-offline puts there (its own
# setup() sets the same value; stated here so the choice is visible).
mathjax_path = "mathjax/tex-chtml.js"

# -- Intersphinx (offline-safe, see the module docstring) --------------------
_INTERSPHINX_SITES = {
    "python": "https://docs.python.org/3",
    "numpy": "https://numpy.org/doc/stable",
    "scipy": "https://docs.scipy.org/doc/scipy",
    "sympy": "https://docs.sympy.org/latest",
    "matplotlib": "https://matplotlib.org/stable",
    "control": "https://python-control.readthedocs.io/en/latest",
    "distributed": "https://distributed.dask.org/en/stable",
}
_mode = os.environ.get("PPFCTL_INTERSPHINX", "local").strip().lower()
if _mode not in ("local", "online", "off"):
    raise ValueError(f"PPFCTL_INTERSPHINX = {_mode!r} is invalid: must be local, "
                     "online or off")
intersphinx_mapping: dict = {}
for _name, _url in _INTERSPHINX_SITES.items():
    _inv = DOCS / "_intersphinx" / f"{_name}.inv"
    if _mode == "online":
        intersphinx_mapping[_name] = (_url, None)
    elif _mode == "local" and _inv.is_file():
        intersphinx_mapping[_name] = (_url, str(_inv))
intersphinx_timeout = 10

# -- Nitpicky references -----------------------------------------------------
nitpicky = True
_EXTERNAL = {
    "control": [r"control(\..*)?"],
    "numpy": [r"numpy(\..*)?", r"np\..*", r"ndarray", r"array_like"],
    "scipy": [r"scipy(\..*)?"],
    "distributed": [r"distributed(\..*)?", r"dask(\..*)?"],
    "sympy": [r"sympy(\..*)?", r"sp\..*"],
    "matplotlib": [r"matplotlib(\..*)?", r"mpl\..*", r"plt\..*"],
    "python": [r"(int|float|str|bool|dict|list|tuple|set|bytes|object|type|None|"
               r"callable|Callable|Any|Mapping|Sequence|Iterable|Iterator|"
               r"Optional|Union)",
               r"(typing|collections\.abc|os|argparse|pathlib|dataclasses)\..*"],
}
nitpick_ignore_regex = [(r"py:.*", pat) for name, pats in _EXTERNAL.items()
                        if name not in intersphinx_mapping for pat in pats]

# -- sphinx-gallery ----------------------------------------------------------
os.environ.setdefault("MPLBACKEND", "Agg")
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": str(DOCS / "auto_examples"),
    "filename_pattern": r"/plot_",          # execute every plot_*.py
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "gallery_order.ExampleOrder",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "reference_url": {"ppfctl": None},
    "backreferences_dir": None,
    "show_memory": False,
    # its sg_execution_times pages load jQuery and DataTables from CDNs, which
    # an offline reader does not get; the build log prints the same times
    "write_computation_times": False,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "capture_repr": ("_repr_html_", "__repr__"),
}
