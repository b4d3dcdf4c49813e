"""The Sphinx site in docs/site: it builds with warnings as errors, and its Python examples run."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SITE = REPO_ROOT / "docs" / "site"
# Pages whose ```python blocks are complete programs (run in a fresh namespace each, in a scratch folder).
EXAMPLE_PAGES = (
    "index.md",
    "quickstart.md",
    "algorithms/dpg.md",
    "algorithms/spg.md",
    "step_rules.md",
    "features.md",
    "environments.md",
    "experiments.md",
    "extending.md",
    "exploration.md",
)


def python_blocks(page: str) -> list[str]:
    """:return: the ```python code blocks of a Markdown page of the site"""
    return re.findall(r"^```python\n(.*?)^```", (SITE / page).read_text(encoding="utf-8"), re.MULTILINE | re.DOTALL)


@pytest.fixture
def registries():
    """Restore what the examples register (a schedule, a feature map, an env) after the test."""
    import gymnasium as gym

    from sb3_dpg.common.exploration import EXPLORATION_RULES
    from sb3_dpg.common.features import FEATURE_MAPS
    from sb3_dpg.common.step_rules import SCHEDULES, STEP_RULES

    saved = [(registry, dict(registry)) for registry in (SCHEDULES, STEP_RULES, EXPLORATION_RULES, FEATURE_MAPS, gym.registry)]
    yield
    for registry, content in saved:
        registry.clear()
        registry.update(content)


@pytest.mark.parametrize("page", EXAMPLE_PAGES)
def test_the_examples_of_a_page_run(page, tmp_path, monkeypatch, registries):
    blocks = python_blocks(page)
    assert blocks, f"{page} has no Python example"
    monkeypatch.chdir(tmp_path)  # the examples save models and results into the working directory
    for index, block in enumerate(blocks):
        exec(compile(block, f"{page}, example {index + 1}", "exec"), {"__name__": f"docs_example_{index}"})


def test_the_site_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx", reason="the docs extra is not installed: pip install -e '.[docs]'")
    pytest.importorskip("myst_parser", reason="the docs extra is not installed: pip install -e '.[docs]'")
    pytest.importorskip("furo", reason="the docs extra is not installed: pip install -e '.[docs]'")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(SITE), str(tmp_path / "html")]
    build = subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-5000:] + build.stderr[-5000:]
    for page in ("index", "algorithms/dpg", "algorithms/spg", "step_rules", "exploration", "extending", "api/common"):
        assert (tmp_path / "html" / f"{page}.html").is_file(), page
    api = (tmp_path / "html" / "api" / "common.html").read_text(encoding="utf-8")
    assert 'id="sb3_dpg.common.planning.plan_trials"' in api  # autodoc read the docstrings
    defaults = (tmp_path / "html" / "defaults.html").read_text(encoding="utf-8")
    assert "constructor defaults }}" not in defaults and defaults.count("<tr") == 2 + len(constructor_defaults())


def constructor_defaults() -> set[str]:
    """:return: the constructor arguments the defaults page has a row for (one more for default_decay)"""
    spec = importlib.util.spec_from_file_location("sb3_dpg_docs_conf", SITE / "conf.py")
    assert spec is not None and spec.loader is not None
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    return {name for cls in conf.sb3_dpg.ALGORITHMS.values() for name in conf.constructor_defaults(cls)}


def test_every_module_of_the_package_is_in_the_api_reference():
    """A new module gets its docstrings into the site: each one has an ``automodule`` entry on an API page."""
    entries = {
        line.split("::", 1)[1].strip()
        for page in (SITE / "api").glob("*.rst")
        for line in page.read_text(encoding="utf-8").splitlines()
        if line.startswith(".. automodule::")
    }
    package = REPO_ROOT / "sb3_dpg"
    modules = {
        ".".join(path.relative_to(REPO_ROOT).with_suffix("").parts)
        for path in package.rglob("*.py")
        if path.name not in ("__init__.py", "version.py")  # version.py holds only __version__
    }
    assert modules - entries == set()
