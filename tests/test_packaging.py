"""The package list of pyproject.toml holds every package of the source tree, so a wheel carries them all."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_of_the_tree_is_listed_in_pyproject() -> None:
    """setuptools ships only the packages named in ``[tool.setuptools] packages``; an editable install hides a missing
    one (it maps the whole folder), a wheel does not. The list must equal the folders with an ``__init__.py``."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"]) - set(setuptools["package-dir"])  # loopkin.urdf is mapped from urdf/
    tree = {".".join(p.parent.relative_to(ROOT / "src").parts) for p in (ROOT / "src" / "loopkin").rglob("__init__.py")}
    assert listed == tree, f"missing from pyproject: {sorted(tree - listed)}; not in the tree: {sorted(listed - tree)}"
