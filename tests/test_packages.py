"""Each package of the core says what it offers: its __init__.py lists its public API in __all__, and every
name there is importable (the layers between packages are import-linter's contracts: scripts/test)."""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src"
PACKAGES = sorted(".".join(p.parent.relative_to(SRC).parts) for p in (SRC / "adrl").rglob("__init__.py"))


@pytest.mark.parametrize("package", PACKAGES)
def test_a_package_lists_its_public_api(package: str):
    module = importlib.import_module(package)
    assert isinstance(getattr(module, "__all__", None), list), f"{package}/__init__.py has no __all__"
    for name in module.__all__:
        assert hasattr(module, name) or importlib.util.find_spec(f"{package}.{name}") is not None, \
            f"{package}.__all__ names {name!r}, which is neither an attribute nor a submodule"
