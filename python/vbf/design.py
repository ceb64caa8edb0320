"""Feeder designs: the design file's keys, TOML in and out, immutable updates.

A :class:`Design` holds one value per dotted key (``"springs.leaf.thickness"``), in the
units of the design file (metres, kilograms, seconds, degrees and Hz where the key's
name says so). The keys, their defaults and every range check live in the Rust core
(``vbf._core.design_keys()``); this module only reads and writes TOML and nests and
flattens tables.
"""

from __future__ import annotations

import math
import numbers
import re
import stat
import sys
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, Union

import numpy as np

from . import _core

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

Value = Union[float, int, str]

#: The design-file keys as the core defines them: name, kind, default, unit, description.
KEYS: tuple[dict[str, Any], ...] = tuple(_core.design_keys())
KEY_NAMES: tuple[str, ...] = tuple(k["name"] for k in KEYS)
_KEY_BY_NAME = {k["name"]: k for k in KEYS}


_INDEXED = re.compile(r"^(?P<table>[\w.]+)\[(?P<index>\d+)\]\.(?P<rest>.+)$")


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables to dotted keys; arrays of tables (``[[springs.stack]]``) to
    ``springs.stack[i].key``."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(_flatten(value, name + "."))
        elif isinstance(value, list) and value and all(isinstance(v, Mapping) for v in value):
            for i, entry in enumerate(value):
                flat.update(_flatten(entry, f"{name}[{i}]."))
        else:
            flat[name] = value
    return flat


def _nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """The inverse of :func:`_flatten`."""
    nested: dict[str, Any] = {}
    for name, value in flat.items():
        node = nested
        m = _INDEXED.match(name)
        if m:
            *tables, last = m["table"].split(".")
            for t in tables:
                node = node.setdefault(t, {})
            entries = node.setdefault(last, [])
            index = int(m["index"])
            entries.extend({} for _ in range(index + 1 - len(entries)))
            node, name = entries[index], m["rest"]
        *tables, leaf = name.split(".")
        for t in tables:
            node = node.setdefault(t, {})
        node[leaf] = value
    return nested


def _python_value(value: Any) -> Any:
    """A numpy scalar (``np.int64(3)``, an element of a swept array) or 0-d array (as
    xarray's ``.values`` gives) as the Python value it holds; anything else as it is."""
    if getattr(value, "shape", None) == () and hasattr(value, "item"):
        return value.item()
    return value


#: The largest text file vbf reads (a design, a sweep spec, a measured CSV of ~10⁶ rows).
_MAX_TEXT_BYTES = 256 * 2**20


def _read_text(path: Path, encoding: str = "utf-8-sig", hint: str = "") -> str:
    """The text of ``path``; a ValueError naming the file when it cannot be read or is
    not UTF-8 (``hint`` added to that message). A leading byte-order mark is dropped
    (utf-8-sig): editors on Windows may start a UTF-8 file with one, and TOML, which
    does not allow it, had called the file's first line an "Invalid statement"."""
    try:
        # Regular files only, and of a size a design, spec or measurement has: /dev/zero,
        # /dev/urandom or a FIFO would be read forever (or until memory ran out).
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{path}: not a regular file" + (" (a directory)" if stat.S_ISDIR(info.st_mode) else ""))
        if info.st_size > _MAX_TEXT_BYTES:
            raise ValueError(f"{path}: {info.st_size / 2**20:.0f} MiB, more than a text input of vbf can be ({_MAX_TEXT_BYTES // 2**20} MiB)")
        return path.read_text(encoding=encoding)
    except OSError as e:
        raise ValueError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError as e:
        # utf-8-sig counts from after a byte-order mark.
        at = e.start + (3 if encoding == "utf-8-sig" and path.read_bytes()[:3] == b"\xef\xbb\xbf" else 0)
        raise ValueError(f"{path}: not a text file in UTF-8 (byte {at}: {e.reason}{hint})") from None


_FLOAT_MAX = sys.float_info.max


def _show_int(value: int) -> str:
    """An integer as a person reads it: 10**400 as "1.000000e+400", not its 401 digits."""
    try:
        digits = str(abs(value))
    except ValueError:  # beyond Python's limit on converting integers to text (4300 digits)
        return f"{'-' if value < 0 else ''}an integer of about 10**{int(value.bit_length() * math.log10(2))}"
    if len(digits) <= 20:
        return str(value)
    return f"{'-' if value < 0 else ''}{digits[0]}.{digits[1:7]}e+{len(digits) - 1}"


def _plain_values(flat: Mapping[str, Any]) -> dict[str, Value]:
    """The values as Python numbers and strings (numpy scalars and 0-d arrays as the
    int or float they hold); booleans and anything else refused."""
    out: dict[str, Value] = {}
    for name, value in flat.items():
        value = _python_value(value)
        if isinstance(value, bool) or not isinstance(value, (numbers.Real, str)):
            raise TypeError(f"{name} = {value!r}: must be a number" + (" or a string" if name in ("drive.pitch", "springs.leaf.torsion") else ""))
        if isinstance(value, int) and not -_FLOAT_MAX <= value <= _FLOAT_MAX:  # 10**400 in a file: no float holds it
            raise ValueError(f"{name} = {_show_int(value)}: beyond the range of a floating-point number (±1.8e308)")
        out[name] = value
    return out


class Design(Mapping[str, Value]):
    """An immutable, checked feeder design.

    Behaves as a read-only mapping from dotted keys to values; every value is checked
    by the core when the design is made, and the message names the key and the value.

    >>> d = Design.default()
    >>> d["springs.leaf.thickness"]
    0.004
    >>> thicker = d.replace(**{"springs.leaf.thickness": 0.0045})
    >>> thicker["springs.leaf.thickness"], d["springs.leaf.thickness"]
    (0.0045, 0.004)
    """

    __slots__ = ("_values",)
    _values: dict[str, Value]

    def __init__(self, values: Mapping[str, Any]) -> None:
        """From a flat ``{dotted key: value}`` mapping; missing keys take their defaults."""
        if not isinstance(values, Mapping):
            raise TypeError(f"values: expected a mapping of dotted design keys to values, got {type(values).__name__}")
        flat = _plain_values(values)
        try:
            normalized = _core.normalize_design(flat)
        except ValueError as e:
            raise ValueError(str(e) + _unit_slip_hint(flat, str(e))) from None
        object.__setattr__(self, "_values", dict(normalized))

    # -- construction -------------------------------------------------------------
    @classmethod
    def default(cls) -> "Design":
        """The embedded default design (see docs/default-design.md for its sources)."""
        return cls(_core.default_design())

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Design":
        """From nested tables as in the TOML file (``{"bowl": {"mass": 12.0}, ...}``);
        flat dotted keys are accepted too. Values no feeder has (a 50 m leaf, E = 206 Pa)
        raise a :class:`PlausibilityWarning`: most often a unit slip."""
        if not isinstance(data, Mapping):
            raise TypeError(f"data: expected a mapping of tables (as a TOML file's), got {type(data).__name__}")
        flat = _flatten(data)
        # An empty [base] (or one of empty sub-tables) leaves no key behind, and the design
        # would be analysed on a fixed base without a word.
        if isinstance(data.get("base"), Mapping) and not _has_base(flat):
            raise ValueError("[base]: the table is empty: base.mass is required but missing (remove the table for a fixed base)")
        # So would an empty [part] leave the analysis without its feed rate, unsaid.
        if isinstance(data.get("part"), Mapping) and not any(k.startswith("part.") for k in flat):
            raise ValueError("[part]: the table is empty: part.mu_static, part.mu_kinetic and part.length (m) are required "
                             "(part.restitution and part.gap default to 0; remove the table for no part)")
        design = cls(flat)
        # More [[springs.stack]] entries than stacks: the extra ones, when empty, leave
        # no key behind to be refused (a non-empty one is), and would be lost unsaid.
        springs = data.get("springs")
        stacks = springs.get("stack") if isinstance(springs, Mapping) else None
        if isinstance(stacks, list) and len(stacks) > int(design["springs.count"]):
            raise ValueError(f"springs.stack: {len(stacks)} entries, but springs.count = {design['springs.count']} (one entry per stack, in order)")
        _warn_if_implausible(design._values)
        return design

    @classmethod
    def from_toml_string(cls, text: str, source: str = "<string>") -> "Design":
        if not isinstance(text, str):
            raise TypeError(f"text: expected the TOML text as a str, got {type(text).__name__}")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{source}: invalid TOML: {e}") from None
        return cls.from_dict(data)

    @classmethod
    def from_toml(cls, path: Union[str, Path]) -> "Design":
        """Read a design file. TOML syntax errors give the line and column."""
        path = Path(path)
        return cls.from_toml_string(_read_text(path), source=str(path))

    # -- access -------------------------------------------------------------------
    def __getitem__(self, key: str) -> Value:
        try:
            return self._values[key]
        except KeyError:
            raise KeyError(f"unknown key {key!r}{_did_you_mean(key, KEY_NAMES)}; valid keys: {', '.join(KEY_NAMES)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def get(self, key: str, default: Any = None) -> Any:  # type: ignore[override]
        return self._values.get(key, default)

    def replace(self, **changes: Any) -> "Design":
        """A copy with some keys changed: ``d.replace(**{"bowl.mass": 10.0})``; a value of
        ``None`` removes a key (an optional table's key, or one that has a default)."""
        values = {**self._values, **changes}
        return Design({k: v for k, v in values.items() if v is not None})

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Design is immutable: use design.replace(**{key: value})")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Design) and self._values == other._values

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._values.items())))

    # -- output -------------------------------------------------------------------
    def to_flat(self) -> dict[str, Value]:
        """``{dotted key: value}`` with every key."""
        return dict(self._values)

    def to_dict(self) -> dict[str, Any]:
        """Nested tables as in the TOML file; ``Design.from_dict(d.to_dict()) == d``."""
        return _nest(self._values)

    def to_toml(self) -> str:
        """The design as a TOML file that reads back to an equal design."""
        lines: list[str] = []
        _emit_table(self.to_dict(), [], lines)
        return "\n".join(lines).lstrip("\n") + "\n"

    @property
    def is_symmetric(self) -> bool:
        """No ``[[springs.stack]]`` overrides and no ``[base]``: the paper's feeder."""
        return not any(k.startswith(("springs.stack[", "base.")) for k in self._values)

    def _repr_html_(self) -> str:
        return _html_table([(k, _toml_value(v), _unit(k)) for k, v in self._values.items()], "vbf.Design")

    def __repr__(self) -> str:
        width = max(len(k) for k in self._values)
        rows = [f"  {k:<{width}}  {_toml_value(v):>14}  {_unit(k)}" for k, v in self._values.items()]
        return "Design(\n" + "\n".join(rows) + "\n)"


def _show(x: float) -> str:
    """A value as the core shows it (``vbf_core::error::show``): whole numbers without
    ".0", others in their shortest round-trip form."""
    x = float(x)
    return str(int(x)) if math.isfinite(x) and x.is_integer() and abs(x) < 1e15 else repr(x)


def _did_you_mean(name: Any, valid: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the valid name a user most likely meant, else "":
    the core's rule for unknown keys (``vbf_core::error::did_you_mean``: a unit suffix
    left off, ``drive.frequency`` → ``drive.frequency_hz``, else the unique nearest
    within two edits, ``bowl.mas`` → ``bowl.mass``, else the unique name one table level
    apart, ``springs.length`` → ``springs.leaf.length``), for the names Python checks."""
    meant = _core.did_you_mean(name, list(valid)) if isinstance(name, str) else None
    return f" (did you mean {meant!r}?)" if meant is not None else ""


_ERROR_KEY = re.compile(r"^(?P<key>[\w.\[\]]+) = ")

#: Units people type by mistake: (smallest |value| that suggests it, factor to SI, unit).
_SLIPS = {"m": ((1.0, 1e-3, "mm"),), "Pa": ((0.0, 1e9, "GPa"), (0.0, 1e6, "MPa"))}


def _unit_slip_hint(flat: Mapping[str, Any], message: str) -> str:
    """When a rejected value would be fine in another common unit, say so."""
    m = _ERROR_KEY.match(message)
    if not m or m["key"] not in flat or isinstance(flat[m["key"]], str):
        return ""
    key, value = m["key"], float(flat[m["key"]])
    unit = _unit(key)
    for smallest, factor, typed in _SLIPS.get(unit, ()):
        if abs(value) < smallest or (unit == "Pa" and abs(value) >= 1e6):
            continue
        try:
            _core.normalize_design({**flat, key: value * factor})
        except (ValueError, TypeError):
            continue
        return f" (did you give {typed}? {value:g} {typed} = {value * factor:g} {unit}; the design file is in SI units)"
    return ""


class PlausibilityWarning(UserWarning):
    """A value the model accepts but no bowl feeder has: most often a unit slip."""


#: Beyond these a value is accepted but almost surely typed in the wrong unit.
_IMPLAUSIBLE = {"m": (lambda v: abs(v) > 5.0, 1e-3, "mm"), "Pa": (lambda v: 0 < v < 1e8, 1e9, "GPa")}


def _warn_if_implausible(values: Mapping[str, Any]) -> None:
    import warnings

    slips = 0
    for key, value in values.items():
        if isinstance(value, str) or key.endswith((".count", "_deg", "_hz")) or key.startswith("tolerances."):
            continue
        rule = _IMPLAUSIBLE.get(_unit(key))
        if rule and rule[0](float(value)):
            test, factor, typed = rule
            slips += 1
            warnings.warn(
                f"{key} = {value:g} {_unit(key)} is implausible for a bowl feeder; did you give {typed}? "
                f"({value:g} {typed} = {value * factor:g} {_unit(key)})",
                PlausibilityWarning,
                stacklevel=3,
            )
    # After a unit slip the working mode is wrong too (a 50 m leaf width puts it at 78 kHz),
    # and the damping ratio with it: a second warning would blame the right ν.
    if not slips:
        _warn_if_damping_ratio(values)


#: A bowl feeder's damping ratio is a few per cent; above this, at the working mode, the
#: value given as ν is almost surely the damping ratio ζ (0.02 makes ζ ≈ 7 at 110 Hz).
_MAX_DAMPING_RATIO = 0.3


def _mode_frequencies_hz(flat: dict[str, Any]) -> tuple[float, float | None]:
    """The working mode (Hz) as the analysis picks it, and on a base the lowest of the
    twelve modes (None on a fixed base): the analysis's numbers without its search of
    the resonance peak (0.01–0.1 ms, on every design file read; the full analysis had
    taken 10 ms on a base). A ValueError when the design's values make no model."""
    working_hz = float(_core.working_state(flat)["nearest_mode_hz"])
    lowest_hz = float(np.min(_core.design_modes(flat)[0])) if _has_base(flat) else None
    return working_hz, lowest_hz


def _warn_if_damping_ratio(values: Mapping[str, Any]) -> None:
    """drive.damping is ν (s, C = νK), whose damping ratio at a mode of angular frequency
    ω is ζ = νω/2; the working mode is the analysis's (on a base not the lowest axial
    mode). The feet's ``damping`` ν_f (C = ν_f K_f) likewise, at the lowest of the twelve
    modes, where ν_f ω/2 is smallest; typed for it, a loss factor of 0.1 makes that
    ratio about 4 (examples/designs/on-feet.toml)."""
    import warnings

    try:
        working_hz, lowest_hz = _mode_frequencies_hz(dict(values))
    except (ValueError, TypeError, KeyError):  # a design the model cannot analyse says so when analysed
        return
    omega = 2.0 * math.pi * working_hz
    nu = float(values["drive.damping"])
    zeta = 0.5 * nu * omega
    if math.isfinite(zeta) and zeta > _MAX_DAMPING_RATIO:
        warnings.warn(
            f"drive.damping = {nu:g} s is implausible for a bowl feeder: it is ν (C = νK), a damping ratio νω/2 = {zeta:.3g} "
            f"at the working mode ({working_hz:.2f} Hz); did you give the damping ratio ζ? ν = 2ζ/ω = {2.0 * nu / omega:.4g} s for ζ = {nu:g}",
            PlausibilityWarning,
            stacklevel=4,
        )
    # Rubber's loss factor is about 0.05 to 0.2 (docs/off-axis.md), a damping ratio η/2 of
    # 0.025 to 0.1 at resonance: past the same 0.3 no rubber foot is that damped.
    nu_feet = float(values.get("base.feet.damping", 0.0))
    if lowest_hz is not None and nu_feet > 0.0:
        omega = 2.0 * math.pi * lowest_hz
        zeta = 0.5 * nu_feet * omega
        if math.isfinite(zeta) and zeta > _MAX_DAMPING_RATIO:
            warnings.warn(
                f"base.feet.damping = {nu_feet:g} s is implausible for rubber feet: it is ν_f (C = ν_f K_f), a damping ratio "
                f"ν_f ω/2 = {zeta:.3g} at the lowest mode ({lowest_hz:.2f} Hz); did you mean "
                f"loss_factor = {nu_feet:g} (η, rubber about 0.05 to 0.2), or the damping ratio ζ (ν_f = 2ζ/ω = {2.0 * nu_feet / omega:.4g} s at that mode)?",
                PlausibilityWarning,
                stacklevel=4,
            )


def _html_table(rows: list[tuple[str, str, str]], caption: str) -> str:
    from html import escape

    body = "".join(f"<tr><td><code>{escape(k)}</code></td><td style='text-align:right'>{escape(v)}</td><td>{escape(u)}</td></tr>" for k, v, u in rows)
    return f"<table><caption>{escape(caption)}</caption><tr><th>key</th><th>value</th><th>unit</th></tr>{body}</table>"


def _unit(name: str) -> str:
    info = _KEY_BY_NAME.get(name)
    if info is not None:
        return str(info["unit"])
    leaf = name.rsplit(".", 1)[-1]
    if leaf.endswith("_deg"):
        return "deg"
    return {"mass": "kg", "stiffness_along": "N/m", "stiffness_across": "N/m", "damping": "s", "youngs_modulus": "Pa", "shear_modulus": "Pa", "count": "", "loss_factor": "", "torsion": ""}.get(leaf, "m")


#: The optional tables whose keys a design may carry beyond the design file's own
#: (``[base]``: the base on its feet; ``[[springs.stack]]``: one stack's overrides), and
#: their keys, as crates/vbf-core/src/layout.rs reads them.
_TABLE_PREFIXES = ("base.", "springs.stack[")
_BASE_KEYS = tuple(f"base.{k}" for k in ("mass", "radius_of_gyration", "radius_of_gyration_tilt", "com_height")) + tuple(
    f"base.feet.{k}" for k in ("count", "radius", "height", "stiffness_along", "stiffness_across", "loss_factor", "damping")
)
_STACK_KEY = re.compile(
    r"springs\.stack\[\d+\]\.(azimuth_deg|radius|incline_deg|height|leaf\.(length|thickness|width|count|spacing|youngs_modulus|shear_modulus|torsion))"
)


def _has_base(keys: Iterable[str]) -> bool:
    """Whether a design's (flat) keys hold a ``[base]`` table."""
    return any(k.startswith("base.") for k in keys)


def _stack_past_count(flat: Mapping[str, Any], key: str) -> Union[str, None]:
    """For a ``springs.stack[i]`` key with i past the design's ``springs.count``, the
    message that says so (prefixed by the key); None for a stack the design has."""
    stacks = int(flat["springs.count"])
    if int(key[len("springs.stack["):].split("]")[0]) >= stacks:
        return f"{key}: the design has {stacks} stacks (springs.count), numbered from 0"
    return None


def _key_info(key: str) -> Union[dict[str, Any], None]:
    """A key's description: the design file's (``vbf._core.keys()``), or for a key of the
    ``[base]`` and ``[[springs.stack]]`` tables one made from its name (its unit as a
    design file prints it; counts with the minimum the model checks: 3 feet, 1 leaf)."""
    info = _KEY_BY_NAME.get(key)
    if info is not None or not (key in _BASE_KEYS or _STACK_KEY.fullmatch(key)):
        return info
    leaf = key.rsplit(".", 1)[-1]
    if leaf == "torsion":
        return {"name": key, "kind": "choice", "choices": _KEY_BY_NAME["springs.leaf.torsion"]["choices"], "optional": True}
    info = {"name": key, "kind": "count" if leaf == "count" else "real", "unit": _unit(key), "optional": True}
    if leaf == "count":
        info["minimum"] = 3 if key == "base.feet.count" else 1
    return info


def _comment(path: list[str], key: str) -> str:
    info = _KEY_BY_NAME.get(".".join(path + [key]))
    if info is None:
        return ""
    text = ", ".join(x for x in (info["unit"], info["description"]) if x)
    return f"  # {text}" if text else ""


def _emit_table(table: Mapping[str, Any], path: list[str], lines: list[str], header: str | None = None) -> None:
    scalars = [(k, v) for k, v in table.items() if not isinstance(v, (Mapping, list))]
    if header is not None:
        lines.append("")
        lines.append(header)
    elif scalars and path:
        lines.append("")
        lines.append(f"[{'.'.join(path)}]")
    for k, v in scalars:
        lines.append(f"{k} = {_toml_value(v)}{_comment(path, k)}")
    for k, v in table.items():
        if isinstance(v, Mapping):
            _emit_table(v, path + [k], lines)
        elif isinstance(v, list):
            for entry in v:
                _emit_table(entry, path + [k], lines, header=f"[[{'.'.join(path + [k])}]]")


def _toml_value(v: Value) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        if math.isinf(v):
            return '"inf"'
        return repr(v)
    return str(v)
