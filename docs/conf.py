"""Sphinx configuration of the proactive site: ``make docs`` builds docs/_build/html.

The pages are MyST Markdown; the reference pages that the code defines (the CLI, the
scenario keys, the bundled scenarios) are written into docs/_generated/ from the code before
the build reads them (docs/_ext/generated.py), the API from docstrings by autodoc, and the
tutorials (docs/gallery/tutorial_*.py) run under sphinx-gallery, which renders their output
and figures into docs/tutorials/.  Warnings are errors (``-W -n`` in the Makefile), so a
broken link, an unknown reference or a failing tutorial fails the build.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # read once, at mujoco's import (tutorials render)
os.environ.setdefault("MPLBACKEND", "Agg")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import generated  # noqa: E402

import proactive  # noqa: E402

generated.write_all(HERE / "_generated")

project = "proactive"
author = "the proactive authors"
copyright = "the proactive authors, MIT licence"  # noqa: A001 (Sphinx's name)
release = proactive.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "gallery", "tutorials/*.ipynb", "tutorials/*.py",
                    "tutorials/*.zip", "tutorials/*.codeobj.json", "tutorials/*.md5"]
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3
suppress_warnings = [
    "config.cache",  # sphinx-gallery's configuration holds functions
    "myst.header",  # the generated tables are included under a page's own title
]

nitpicky = True
nitpick_ignore_regex = [
    # types from outside the project, which this offline build has no inventory for
    (r"py:.*", r"(np|numpy|scipy|mujoco|os|pathlib|collections|typing|pydantic|argparse|"
               r"concurrent|enum|dataclasses|tqdm|matplotlib)(\..*)?"),
    (r"py:.*", r"(Path|Any|Mapping|Sequence|Iterable|Callable|PathLike|ndarray|Generator|"
               r"Literal|Annotated|Self)"),
    (r"py:.*", r"(int|float|str|bool|dict|list|tuple|None|bytes|type|object)"),
    # the layers' own types in signatures of the API (their modules are not documented)
    (r"py:class", r"proactive\.(sim|inference|planner)\..*"),
]
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_class_signature = "mixed"
autodoc_preserve_defaults = True
add_module_names = False

html_theme = "furo"
html_title = f"proactive {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
html_copy_source = False

SECTIONS = {"Scenario": "key-top-level", "Floor": "key-floor", "Patch": "key-floor",
            "Robot2": "key-robot2", "Robot1": "key-robot1", "Inference": "key-inference",
            "Loop": "key-loop", "Physics": "key-physics"}
"""The scenario's sections, and the label of their table on the scenario-keys page."""


def _section_signature(app, what, name, obj, options, signature, return_annotation):
    """A section's fields are keyword arguments of its table's keys, not ``*args``."""
    if what == "class" and name.rpartition(".")[2] in SECTIONS:
        return "(**keys)", None
    return None


def _section_fields(app, what, name, obj, options, lines):
    """Point each section at the table of its keys."""
    short = name.rpartition(".")[2]
    if what == "class" and short in SECTIONS:
        table = "[[floor.patches]]" if short == "Patch" else "the table"
        lines += ["", f"Its fields are the keys of {table} in :ref:`{SECTIONS[short]}`, "
                  "each with its type, bound, default and meaning."]


def setup(app):
    app.connect("autodoc-process-signature", _section_signature)
    app.connect("autodoc-process-docstring", _section_fields)


sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "tutorials",
    "filename_pattern": r"tutorial_",  # run every tutorial; their figures are the point
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "abort_on_example_error": True,
    "image_scrapers": ("matplotlib",),
    "capture_repr": (),
    "remove_config_comments": True,
    "show_memory": False,
    "min_reported_time": 1,
    "write_computation_times": True,
}
