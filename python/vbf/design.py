"""Feeder designs: :class:`Design`, the parsed design held in Rust, and the design
file's schema.

A :class:`Design` holds one value per dotted key (``"springs.leaf.thickness"``), in the
units of the design file (metres, kilograms, seconds, degrees and Hz where the key's
name says so). It is parsed and checked once, by the Rust core, when it is made
(``Design.from_toml``, ``Design.from_dict``, ``design.replace``), and handed to every
computation as it is. The keys, their units, defaults, domains, plausible ranges and
documentation live in the core's schema (:func:`schema`).

>>> d = Design.default()
>>> d["springs.leaf.thickness"]
0.004
>>> thicker = d.replace(**{"springs.leaf.thickness": 0.0045})
>>> thicker["springs.leaf.thickness"], d["springs.leaf.thickness"]
(0.0045, 0.004)
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, Union

from . import _core

__all__ = ["Design", "PlausibilityWarning", "schema"]

#: An immutable, checked feeder design (a read-only mapping of dotted keys to values).
Design = _core.Design
Mapping.register(Design)

#: A value the model accepts but no bowl feeder has: most often a unit slip.
PlausibilityWarning = _core.PlausibilityWarning

Value = Union[float, int, str]


def schema() -> list[dict[str, Any]]:
    """Every key a design file may hold, in file order: ``key``, ``table``, ``kind``
    (``real``, ``count``, ``choice`` or ``pitch``), ``unit``, ``default`` (None when
    required, ``"= other.key"`` when it follows another key), ``domain`` (the values
    allowed), ``plausible`` (``[low, high]``: where a real feeder's value lies, the basis
    of the unit-slip warnings), ``doc``, ``optional``, and ``minimum`` (counts) or
    ``choices``. Keys of a ``[[springs.stack]]`` entry are written
    ``springs.stack[i].…``.

    >>> [e["domain"] for e in schema() if e["key"] == "springs.count"]
    ['integer ≥ 2']
    """
    return _core.schema()


#: Every key's schema entry, by key, read once when vbf is imported.
_SCHEMA: dict[str, dict[str, Any]] = {e["key"]: e for e in _core.schema()}

#: The design proper's keys (``[bowl]``, ``[springs]``, ``[springs.leaf]``, ``[drive]``,
#: ``[part]``) as :func:`schema` gives them, each also under its older names ``name``
#: and ``description``.
KEYS: tuple[dict[str, Any], ...] = tuple(
    {**e, "name": e["key"], "description": e["doc"]} for e in _SCHEMA.values() if e["table"] in ("bowl", "springs", "springs.leaf", "drive", "part")
)
KEY_NAMES: tuple[str, ...] = tuple(k["name"] for k in KEYS)


#: The optional tables whose keys a design may carry beyond the design proper's (the
#: key helpers below are for the modules of vbf: the sweeps, tune and fit).
TABLE_PREFIXES = ("base.", "springs.stack[")


def has_base(keys: Iterable[str]) -> bool:
    """Whether a design's (flat) keys hold a ``[base]`` table."""
    return any(k.startswith("base.") for k in keys)


def stack_past_count(flat: Mapping[str, Any], key: str) -> Union[str, None]:
    """For a ``springs.stack[i]`` key with i past the design's ``springs.count``, the
    message that says so (prefixed by the key); None for a stack the design has."""
    stacks = int(flat["springs.count"])
    if int(key[len("springs.stack["):].split("]")[0]) >= stacks:
        return f"{key}: the design has {stacks} stacks (springs.count), numbered from 0"
    return None


def schema_entry(key: str) -> Union[dict[str, Any], None]:
    """The schema's entry of a key as a design writes it (``springs.stack[2].radius`` is
    the entry ``springs.stack[i].radius``)."""
    if key.startswith("springs.stack["):
        index, _, field = key[len("springs.stack["):].partition("].")
        if not index.isdigit():
            return None
        key = f"springs.stack[i].{field}"
    return _SCHEMA.get(key)


def key_info(key: str) -> Union[dict[str, Any], None]:
    """A key's schema entry under the key's own name (``name``), or None for a key no
    design has."""
    entry = schema_entry(key)
    if entry is None or key.startswith("tolerances."):
        return None
    return {**entry, "name": key, "description": entry["doc"], "optional": entry["optional"] or key.startswith(TABLE_PREFIXES)}
