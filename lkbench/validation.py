"""Strict TOML loading and pydantic validation with one-line, file-and-key errors."""

from __future__ import annotations

import math
import os
import stat
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from lkbench.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib  # type: ignore[import-not-found, unused-ignore]

ModelT = TypeVar("ModelT", bound=BaseModel)


class StrictModel(BaseModel):
    """Base of every config schema: unknown keys, wrong types and NaN/inf are errors."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


MAX_FILE_BYTES = 16 * 2**20
"""Largest input file read [bytes]: the shipped TOML files are < 10 kB and the MJCF
< 20 kB; 16 MiB leaves room for grids of 10^5 values while a wrong path (a disk image,
/dev/zero) is refused at once instead of filling the memory."""
MAX_DEPTH = 32
"""Deepest nesting of tables and arrays in a TOML input: a scenario needs 4
(``controllers."x".gains`` = [..]); deeper input is refused before anything recurses on it."""


def read_bytes(path: Path, source: str = "", key: str = "") -> bytes:
    """The content of a regular file of at most ``MAX_FILE_BYTES``; anything else (missing,
    a directory, a device or FIFO, too large, unreadable) raises ConfigError naming
    ``source``/``key`` (default: the file itself)."""
    where, what = (source, key) if source else (str(path), "")
    prefix = f"{path}: " if source else ""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ConfigError(where, what, f"{prefix}file not found") from None
    except OSError as exc:
        raise ConfigError(where, what, f"{prefix}cannot read file ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(where, what, f"{prefix}not a regular file")
    if info.st_size > MAX_FILE_BYTES:
        raise ConfigError(where, what, f"{prefix}file of {info.st_size} bytes is larger than "
                          f"{MAX_FILE_BYTES} bytes")
    try:
        with path.open("rb") as file:
            data = file.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(where, what, f"{prefix}cannot read file ({exc.strerror})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(where, what, f"{prefix}larger than {MAX_FILE_BYTES} bytes")
    return data


def read_text(path: Path, source: str = "", key: str = "") -> str:
    """A regular file as UTF-8 text (see :func:`read_bytes`); other bytes raise ConfigError."""
    data = read_bytes(path, source, key)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        where, what = (source, key) if source else (str(path), "")
        prefix = f"{path}: " if source else ""
        raise ConfigError(where, what, f"{prefix}not UTF-8 text (byte "
                          f"0x{data[exc.start]:02x} at offset {exc.start})") from None


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """TOML text -> table; malformed or too deeply nested text raises ConfigError."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(source, "", f"malformed TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(source, "", f"nested deeper than {MAX_DEPTH} levels") from None
    if nesting_depth(data) > MAX_DEPTH:
        raise ConfigError(source, "", f"nested deeper than {MAX_DEPTH} levels")
    return data


def nesting_depth(value: Any, limit: int = MAX_DEPTH) -> int:
    """Depth of tables and arrays in ``value`` (a scalar: 0), counted up to ``limit`` + 1
    without recursion."""
    deepest, level = 0, [(value, 0)]
    while level:
        node, depth = level.pop()
        children = node.values() if isinstance(node, dict) else node if isinstance(
            node, list) else None
        if children is None:
            continue
        deepest = max(deepest, depth + 1)
        if deepest > limit:
            return deepest
        level.extend((child, depth + 1) for child in children)
    return deepest


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable, non-UTF-8, malformed or too deeply nested
    file raises ConfigError."""
    return parse_toml(read_text(path), str(path))


def validate(
    model: type[ModelT], data: Mapping[str, Any], source: str, prefix: str = ""
) -> ModelT:
    """Validate ``data`` against ``model``; the first problem becomes a ConfigError.

    ``prefix`` is the dotted key of ``data`` inside its file (e.g. ``plants.multibody``).
    """
    try:
        return model.model_validate(dict(data))
    except ValidationError as exc:
        first = exc.errors()[0]
        key = ".".join([prefix] * bool(prefix) + [str(part) for part in first["loc"]])
        raise ConfigError(source, key, _describe(first)) from None


def _describe(error: Any) -> str:
    kind = error["type"]
    value = error.get("input")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "finite_number" or (isinstance(value, float) and not math.isfinite(value)):
        return f"must be a finite number (got {value})"
    message = error["msg"].removeprefix("Value error, ")  # a validator's own sentence
    if isinstance(value, (int, float, str, bool)):
        return f"{message} (got {value!r})"
    return message
