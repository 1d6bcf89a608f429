"""Strict TOML loading and pydantic validation with one-line, file-and-key errors."""

from __future__ import annotations

import math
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


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file; a missing or malformed file raises ConfigError."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(path), "", "file not found") from None
    except OSError as exc:
        raise ConfigError(str(path), "", f"cannot read file ({exc.strerror})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "", f"malformed TOML: {exc}") from None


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
