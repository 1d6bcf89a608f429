"""Reading a Magic Formula tire property file (``.tir``, the TYDEX/ADAMS format).

The subset read is PAC2002 at zero camber (docs/vehicle.md): ``[MODEL]``
``PROPERTY_FILE_FORMAT = 'PAC2002'``, SI ``[UNITS]``, ``[DIMENSION] UNLOADED_RADIUS``,
``[VERTICAL] FNOMIN, VERTICAL_STIFFNESS, VERTICAL_DAMPING``, the scaling factors of
``[SCALING_COEFFICIENTS]`` and the coefficients of ``[LONGITUDINAL_COEFFICIENTS]``,
``[LATERAL_COEFFICIENTS]`` and ``[ALIGNING_COEFFICIENTS]`` that ``tire.PAC_KEYS`` lists.
Other sections and keys (camber, turn slip, overturning and rolling moments, ...) are
accepted and not used. A coefficient that the file does not give is 0, a scaling factor
1. Signs are those of the file format (ISO/TYDEX W axes): a positive slip angle gives a
negative lateral force, so ``PKY1 < 0``.

Syntax: ``[SECTION]`` headers, ``KEY = value`` lines, comments after ``$`` and lines
starting with ``!`` or ``$``, strings in single quotes. A problem is one line naming the
file and the key (``error: FILE: KEY: what is wrong``).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path

from lkbench.errors import ConfigError
from lkbench.validation import read_text
from lkbench.vehicle.tire import PAC_KEYS

FORMAT = "PAC2002"
VERTICAL_KEYS = ("FNOMIN", "VERTICAL_STIFFNESS", "VERTICAL_DAMPING")
REQUIRED = ("UNLOADED_RADIUS", *VERTICAL_KEYS, "PCX1", "PDX1", "PKX1", "PCY1", "PDY1",
            "PKY1", "PKY2", "QBZ1", "QCZ1", "QDZ1")
"""Keys without which the tire is not defined."""
UNITS = {
    "LENGTH": ("meter", "m"), "FORCE": ("newton", "n"), "ANGLE": ("radian", "radians", "rad"),
    "MASS": ("kg", "kilogram"), "TIME": ("second", "sec", "s"),
}  # fmt: skip
"""The SI units the file must declare in ``[UNITS]`` (lkbench converts none)."""
POSITIVE = ("UNLOADED_RADIUS", "FNOMIN", "VERTICAL_STIFFNESS", "PCX1", "PDX1", "PKX1",
            "PCY1", "PDY1", "PKY2", "QCZ1")
_LINE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")


def _section(key: str) -> str:
    """The section a key of ``tire.PAC_KEYS`` (or the vertical and dimension data) is in."""
    if key == "UNLOADED_RADIUS":
        return "DIMENSION"
    if key in VERTICAL_KEYS:
        return "VERTICAL"
    if key.startswith("L"):
        return "SCALING_COEFFICIENTS"
    return {"X": "LONGITUDINAL_COEFFICIENTS", "Y": "LATERAL_COEFFICIENTS",
            "Z": "ALIGNING_COEFFICIENTS"}[key.rstrip("0123456789")[-1]]


SECTIONS = {key: _section(key) for key in dict.fromkeys(("UNLOADED_RADIUS", *VERTICAL_KEYS,
                                                         *PAC_KEYS))}
"""Every key read -> its section."""


def _strip_comment(text: str) -> str:
    """``text`` without a ``$`` comment outside quotes."""
    quoted = False
    for i, char in enumerate(text):
        if char == "'":
            quoted = not quoted
        elif char == "$" and not quoted:
            return text[:i]
    return text


def _sections(text: str, source: str) -> dict[str, dict[str, tuple[str, int]]]:
    """Section -> key -> (raw value, line number)."""
    sections: dict[str, dict[str, tuple[str, int]]] = {}
    current: dict[str, tuple[str, int]] | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw).strip()
        if not line or line.startswith("!"):
            continue
        if line.startswith("["):
            if not line.endswith("]"):
                raise ConfigError(source, f"line {number}", f"malformed section header {line!r}")
            current = sections.setdefault(line[1:-1].strip().upper(), {})
            continue
        match = _LINE.match(line)
        if current is None or match is None:
            continue  # tables such as [SHAPE] rows; keys before any section
        key = match.group(1).upper()
        if key in current:
            raise ConfigError(source, key, f"given twice (lines {current[key][1]} and {number})")
        current[key] = (match.group(2).strip(), number)
    return sections


def _text(value: str) -> str:
    return value.strip().strip("'").strip()


def _number(value: str, source: str, key: str, line: int) -> float:
    try:
        number = float(value.replace("D", "E").replace("d", "e"))
    except ValueError:
        raise ConfigError(source, key, f"not a number: {value!r} (line {line})") from None
    if not math.isfinite(number):
        raise ConfigError(source, key, f"must be a finite number, got {value!r} (line {line})")
    return number


@dataclass(frozen=True)
class TirFile:
    """The PAC2002 data of a ``.tir`` file (SI; ISO/TYDEX signs).

    ``coefficients`` holds every key of ``tire.PAC_KEYS``; ``unloaded_radius`` R0 [m],
    ``vertical_stiffness`` [N/m], ``vertical_damping`` [N s/m].
    """

    path: Path
    coefficients: dict[str, float]
    unloaded_radius: float
    vertical_stiffness: float
    vertical_damping: float

    def __getitem__(self, key: str) -> float:
        return self.coefficients[key]

    def scaled(self, cornering: float = 1.0, friction: float = 1.0) -> TirFile:
        """The tire with ``LKY`` times ``cornering`` and ``LMUX``, ``LMUY`` times
        ``friction`` (an axle's compliance factor, a road's friction)."""
        c = dict(self.coefficients)
        c["LKY"] *= cornering
        c["LMUX"] *= friction
        c["LMUY"] *= friction
        return dataclasses.replace(self, coefficients=c)

    def vector(self) -> tuple[float, ...]:
        """The coefficients in the order of ``tire.PAC_KEYS`` (the C law's table)."""
        return tuple(self.coefficients[key] for key in PAC_KEYS)

    @property
    def nominal_load(self) -> float:
        """F_z0' = FNOMIN LFZO [N]."""
        return self["FNOMIN"] * self["LFZO"]

    def _dfz(self, fz: float) -> float:
        return (fz - self.nominal_load) / self.nominal_load

    def cornering_stiffness(self, fz: float) -> float:
        """|K_y| = -PKY1 F_z0' sin(2 atan(F_z / (PKY2 F_z0'))) LKY [N/rad] at load ``fz`` [N]."""
        fz0 = self.nominal_load
        return -self["PKY1"] * fz0 * math.sin(2.0 * math.atan(fz / (self["PKY2"] * fz0))) * self[
            "LKY"]

    def longitudinal_stiffness(self, fz: float) -> float:
        """K_x = F_z (PKX1 + PKX2 dfz) exp(PKX3 dfz) LKX [N per unit slip ratio]."""
        dfz = self._dfz(fz)
        return fz * (self["PKX1"] + self["PKX2"] * dfz) * math.exp(self["PKX3"] * dfz) * self[
            "LKX"]

    def lateral_friction(self, fz: float) -> float:
        """mu_y = (PDY1 + PDY2 dfz) LMUY [-]."""
        return (self["PDY1"] + self["PDY2"] * self._dfz(fz)) * self["LMUY"]

    def lateral_curvature(self, fz: float) -> float:
        """E_y = (PEY1 + PEY2 dfz) LEY, at most 1 (without the sign term PEY3)."""
        return min(1.0, (self["PEY1"] + self["PEY2"] * self._dfz(fz)) * self["LEY"])

    @property
    def lateral_shape(self) -> float:
        """C_y = PCY1 LCY [-]."""
        return self["PCY1"] * self["LCY"]

    def relaxation_length(self, fz: float) -> float:
        """sigma_alpha = PTY1 sin(2 atan(F_z / (PTY2 F_z0'))) R0 LFZO LSGAL [m]."""
        if self["PTY1"] == 0.0:
            return 0.0
        angle = 2.0 * math.atan(fz / (self["PTY2"] * self.nominal_load))
        return self["PTY1"] * math.sin(angle) * self.unloaded_radius * self["LFZO"] * self[
            "LSGAL"]


def _check_header(sections: dict[str, dict[str, tuple[str, int]]], source: str) -> None:
    model = sections.get("MODEL", {})
    if "PROPERTY_FILE_FORMAT" not in model:
        raise ConfigError(source, "PROPERTY_FILE_FORMAT",
                          f"missing in [MODEL] (lkbench reads '{FORMAT}' files)")
    value, line = model["PROPERTY_FILE_FORMAT"]
    if _text(value).upper() != FORMAT:
        raise ConfigError(source, "PROPERTY_FILE_FORMAT", f"must be '{FORMAT}', the subset "
                          f"lkbench reads, got {_text(value)!r} (line {line})")
    for key, (value, line) in sections.get("UNITS", {}).items():
        allowed = UNITS.get(key)
        if allowed is not None and _text(value).lower() not in allowed:
            raise ConfigError(source, key, f"must be '{allowed[0]}' (lkbench reads SI .tir "
                              f"files only), got {_text(value)!r} (line {line})")


def _check_values(values: dict[str, float], source: str) -> None:
    for key in POSITIVE:
        if values[key] <= 0.0:
            raise ConfigError(source, key, f"must be positive, got {values[key]:g}")
    if values["VERTICAL_DAMPING"] < 0.0:
        raise ConfigError(source, "VERTICAL_DAMPING",
                          f"must be >= 0, got {values['VERTICAL_DAMPING']:g}")
    if values["PKY1"] >= 0.0:
        raise ConfigError(source, "PKY1", f"must be negative (ISO/TYDEX signs: a positive "
                          f"slip angle gives a negative lateral force), got {values['PKY1']:g}")
    for key in PAC_KEYS:
        if key.startswith("L") and values[key] <= 0.0:
            raise ConfigError(source, key, f"scaling factor must be positive, got {values[key]:g}")
    if values["PTY1"] != 0.0 and values["PTY2"] <= 0.0:
        raise ConfigError(source, "PTY2", f"must be positive with PTY1 given, got "
                          f"{values['PTY2']:g}")


def read_tir(path: Path, source: str = "", key: str = "") -> TirFile:
    """Parse and check the ``.tir`` file ``path``.

    ``source``/``key`` name the reference to the file (the vehicle file's key) in the
    error of a missing or unreadable file; problems inside it name ``path`` and the key.

    Raises
    ------
    ConfigError
        One line naming the file and the key.
    """
    where = str(path)
    sections = _sections(read_text(path, source, key), where)
    _check_header(sections, where)
    values: dict[str, float] = {}
    for name, section in SECTIONS.items():
        entry = sections.get(section, {}).get(name)
        if entry is None:
            if name in REQUIRED:
                raise ConfigError(where, name, f"missing in [{section}]")
            values[name] = 1.0 if name.startswith("L") else 0.0
        else:
            values[name] = _number(_text(entry[0]), where, name, entry[1])
    _check_values(values, where)
    return TirFile(
        path=path,
        coefficients={k: values[k] for k in PAC_KEYS},
        unloaded_radius=values["UNLOADED_RADIUS"],
        vertical_stiffness=values["VERTICAL_STIFFNESS"],
        vertical_damping=values["VERTICAL_DAMPING"],
    )
