"""The wheel's contents: every package listed, every data file matched by package-data."""

from __future__ import annotations

import fnmatch
from pathlib import Path

from lkbench.validation import tomllib

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
DATA_SUFFIXES = {".toml", ".xml", ".json", ".csv", ".md", ".tir"}


def _folder(package: str) -> Path:
    mapped = CONFIG.get("package-dir", {})
    return ROOT / mapped[package] if package in mapped else ROOT / package.replace(".", "/")


def test_every_python_package_under_lkbench_is_listed():
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "lkbench").rglob(
        "__init__.py")}
    assert found <= set(CONFIG["packages"])


def test_every_data_file_is_shipped():
    for package in CONFIG["packages"]:
        folder = _folder(package)
        patterns = CONFIG.get("package-data", {}).get(package, [])
        data = [p for p in folder.rglob("*") if p.suffix in DATA_SUFFIXES and p.is_file()
                and "__pycache__" not in p.parts]
        for path in data:
            if path.parent != folder and (path.parent / "__init__.py").exists():
                continue  # belongs to a sub-package of its own
            relative = path.relative_to(folder).as_posix()
            assert any(fnmatch.fnmatch(relative, pattern) for pattern in patterns), (
                f"{path.relative_to(ROOT)} is not shipped in {package}")
