"""
Sphinx configuration of the sb3-dpg documentation.

Build (warnings are errors, as in ``tests/test_docs.py``)::

    pip install -e ".[docs]"
    sphinx-build -W --keep-going -b html docs/site docs/_build/html
"""

from __future__ import annotations

import importlib.util
import inspect
from typing import Any

import sb3_dpg

project = "sb3-dpg"
author = "sb3-dpg developers"
copyright = "sb3-dpg developers"
release = sb3_dpg.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]

# Markdown pages: $...$ and $$...$$ maths (with amsmath environments), ::: fences, definition lists.
myst_enable_extensions = ["amsmath", "colon_fence", "deflist", "dollarmath"]
myst_heading_anchors = 3

# The API reference is read from the docstrings (reST with :param: fields). The optional extras
# (Optuna for tuning, rl_zoo3 for the zoo entry point, dask for the distributed sweeps) are mocked
# when they are not installed, so the docs extra alone builds the whole reference.
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "signature"
_OPTIONAL = ("optuna", "rl_zoo3", "dask", "distributed")
autodoc_mock_imports = [name for name in _OPTIONAL if importlib.util.find_spec(name) is None]

html_theme = "furo"
html_title = f"sb3-dpg {release}"


# ------------------------------------------------------------------------------------------------
# The defaults page: its table is read from the constructors when the site is built, so that it
# cannot fall behind the code.

#: The marker of ``defaults.md`` that the table replaces.
DEFAULTS_MARKER = "{{ constructor defaults }}"

# Arguments that set up the run rather than the algorithm.
_PLUMBING = {"self", "policy", "env", "eval_env", "tensorboard_log", "verbose", "seed", "device", "_init_setup_model"}


def constructor_defaults(cls: type) -> dict[str, Any]:
    """:return: every constructor argument's default, from the class of the MRO that declares it last"""
    defaults: dict[str, Any] = {}
    for klass in cls.__mro__:
        if "__init__" in vars(klass) and klass.__module__.startswith("sb3_dpg"):
            for name, parameter in inspect.signature(klass.__init__).parameters.items():
                if parameter.default is not inspect.Parameter.empty and name not in _PLUMBING:
                    defaults.setdefault(name, parameter.default)
    return defaults


def defaults_table() -> str:
    """:return: a Markdown table: one row per constructor argument, one column per algorithm"""
    classes = list(sb3_dpg.ALGORITHMS.values())
    defaults = {cls.__name__: constructor_defaults(cls) for cls in classes}
    names = list(dict.fromkeys(name for cls in classes for name in defaults[cls.__name__]))
    lines = ["| argument | " + " | ".join(cls.__name__ for cls in classes) + " |", "|---" * (len(classes) + 1) + "|"]
    for name in names:
        cells = [f"`{defaults[cls.__name__][name]!r}`" if name in defaults[cls.__name__] else "" for cls in classes]
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    decays = [f"`{getattr(cls, 'default_decay', {})!r}`" for cls in classes]
    lines.append("| `default_decay` (class attribute) | " + " | ".join(decays) + " |")
    return "\n".join(lines)


def _fill_defaults(app: Any, docname: str, source: list[str]) -> None:
    if docname == "defaults":
        source[0] = source[0].replace(DEFAULTS_MARKER, defaults_table())


def setup(app: Any) -> dict[str, Any]:
    app.connect("source-read", _fill_defaults)
    return {"parallel_read_safe": True}
