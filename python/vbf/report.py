"""The words and numbers a person reads: the text of ``vbf analyze`` and the JSON of
``--json``, formatted from the analysis the core returns (nothing is computed here)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["analysis_text", "azimuth_note", "feed_lines", "json_text", "plain", "stalls_note"]


def plain(value: Any) -> Any:
    """Plain Python values: dicts without their private ("_") keys, arrays as lists."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items() if not str(k).startswith("_")}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def json_text(value: Any, indent: int | None = 2) -> str:
    """JSON of :func:`plain` values with every non-finite number as null: JSON has no
    NaN or Infinity (Python writes them, strict readers such as jq refuse them)."""

    def finite(x: Any) -> Any:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: finite(v) for k, v in x.items()}
        if isinstance(x, list):
            return [finite(v) for v in x]
        return x

    return json.dumps(finite(plain(value)), indent=indent, allow_nan=False)


def _mode_lines(a: Any) -> list[str]:
    """The report's natural frequencies: the axial modes, and the working one, which
    the margin is taken from, named (on a fixed base the axial mode nearest the drive;
    "axial (working) modes" had called both axial modes working). On a base the axial
    modes are four (two of bowl and base bouncing together on the feet as well), and
    the working one is the nearest to the drive among the half with the largest share
    of their potential energy in the springs."""
    m = a.modes
    axial, every = list(m["axial_hz"]), list(m["all_hz"])
    if len(axial) == 2:
        lines = [
            f"  axial modes             {axial[0]:10.2f} Hz  {axial[1]:10.2f} Hz",
            f"  working mode            {a.resonance['_nearest_mode_hz']:10.2f} Hz (the axial mode nearest the drive)",
        ]
    else:
        lines = [
            "  axial modes             " + "  ".join(f"{x:.2f}" for x in axial) + " Hz",
            f"  working mode            {a.resonance['_nearest_mode_hz']:10.2f} Hz (the axial mode of the springs nearest the drive)",
        ]
    count = {6: "six", 12: "twelve"}.get(len(every), str(len(every)))
    return [*lines, f"  all {count} modes{' ' * (14 - len(count))}" + "  ".join(f"{x:.1f}" for x in every) + " Hz"]


def _parts_lines(a: Any) -> list[str]:
    """Whether parts hop: at the track point (R, 0, h), and for a design whose track
    moves differently around the circumference (unequal stacks, a base) wherever the
    throw number is largest, since a part hops where it exceeds 1 anywhere."""
    h, c = a.hop, a.circumference
    lines = [f"  normal amplitude        {h['normal_amplitude'] * 1e3:10.4f} mm" + ("  (at azimuth 0°)" if c is not None else "")]
    if c is None:
        verdict = "parts hop (Γ > 1)" if h["hops"] else "parts stay on the track (Γ ≤ 1)"
        return [*lines, f"  throw number Γ          {h['throw_number']:10.3f}  -> {verdict}"]
    worst = int(np.argmax(c["throw_number"]))
    lines.append(f"  throw number Γ          {h['throw_number']:10.3f}  at azimuth 0°, {c['throw_min']:.3f} to {c['throw_max']:.3f} around the track")
    if c["throw_min"] > 1.0:
        verdict = "parts hop everywhere (Γ > 1 at every azimuth)"
    elif c["throw_max"] > 1.0:
        verdict = f"parts hop where Γ > 1 (largest at azimuth {c['azimuth_deg'][worst]:.0f}°) and stay on it elsewhere"
    else:
        verdict = "parts stay on the track everywhere (Γ ≤ 1 at every azimuth)"
    return [*lines, f"                          -> {verdict}"]


def analysis_text(a: Any) -> str:
    """The text of ``vbf analyze``: modes, side of resonance, stroke, tilt, throw number,
    and the circumference, the base and the feed where the analysis has them."""
    d = a.design
    r, t, h, res = a.response, a.track, a.hop, a.resonance
    f = d["drive.frequency_hz"]
    lines = [
        "vbf analysis",
        "",
        "Natural frequencies",
        *_mode_lines(a),
        "",
        "Resonance",
        f"  drive                   {f:10.2f} Hz, {res['side']} the nearest {'working' if a.base is not None else 'axial'} mode "
        f"({res['_nearest_mode_hz']:.2f} Hz), margin {100 * res['margin']:+.1f} %",
        f"  largest ellipse (ab)    {res['frequency_hz']:10.2f} Hz" if math.isfinite(res["frequency_hz"])
        else "  largest ellipse (ab)          none: the track moves on a line at every frequency",
        "",
        f"Response at {f:g} Hz",
        f"  rotation θz             {r['theta_amplitude'] * 1e3:10.4f} mrad   phase {math.degrees(r['theta_phase']):8.2f}°",
        f"  axial z                 {r['z_amplitude'] * 1e3:10.4f} mm     phase {math.degrees(r['z_phase']):8.2f}°",
        f"  phase difference        {math.degrees(r['phase_difference']):10.2f}°",
        "",
        f"Track at R = {d['bowl.track_radius'] * 1e3:g} mm" + (f", {d['bowl.track_height'] * 1e3:g} mm above the origin" if d["bowl.track_height"] else ""),
        f"  stroke (2a)             {2e3 * t['semi_major']:10.4f} mm",
        f"  semi-axes a, b          {t['semi_major'] * 1e3:10.4f} mm  {t['semi_minor'] * 1e3:.4g} mm",
        f"  tilt of major axis      {t['tilt_deg']:10.2f}° from the horizontal tangent",
        f"  eccentricity            {t['eccentricity']:10.6f}",
        "",
        f"Parts (track angle {d['bowl.track_angle_deg']:g}°)",
        *_parts_lines(a),
    ]
    c = a.circumference
    if c is not None:
        spots = c["dead_spots_deg"]
        lines += [
            "",
            f"Around the circumference ({len(c['azimuth_deg'])} azimuths)",
            f"  along-track amplitude   mean {c['mean_along_amplitude'] * 1e3:.4f} mm, worst {100 * c['worst_ratio']:.1f} % of the mean",
            f"  throw number            {c['throw_min']:.3f} to {c['throw_max']:.3f}",
            f"  dead spots (< {100 * c['dead_spot_fraction']:.0f} % of the mean)  "
            + (", ".join(f"{a:.0f}°" for a in spots) if spots else "none"),
        ]
    b = a.base
    if b is not None:
        # A pure torque (pitch infinite) has no force to compare the floor's with: its
        # transmissibility is the floor's moment over the drive torque.
        torque_only = str(d["drive.pitch"]) == "inf"
        lines += [
            "",
            f"Base on feet at {f:g} Hz",
            f"  base axial motion       {b['z_amplitude'] * 1e3:10.4f} mm",
            f"  force on the floor      {b['force_amplitude']:10.3f} N" + ("" if torque_only else f"  (transmissibility {b['transmissibility']:.4f})"),
            f"  moment on the floor     {b['moment_amplitude']:10.3f} N·m" + (f"  (transmissibility {b['transmissibility']:.4f}, moment over drive torque)" if torque_only else ""),
        ]
    if a.feed is not None:
        lines += feed_lines(a.feed, d, a.circumference)
    return "\n".join(lines)


def stalls_note(stalls: list[float], points: int) -> str:
    """Where the parts do not move up the track (``feed_around``'s ``stalls_deg`` of
    ``points`` azimuths), as the reports say it."""
    if not stalls:
        return "the parts move up the track everywhere"
    if len(stalls) == points:
        return "the parts move up the track nowhere"
    return f"the parts do not move up the track at {_azimuth_ranges(stalls, 360 / points)}"


def _azimuth_ranges(azimuths: list[float], step: float) -> str:
    """Equally spaced azimuths (deg, ascending) as ranges, a range through 0° joined:
    [0, 5, 10, 350, 355] → "350°–10°"."""
    runs: list[list[float]] = []
    for x in azimuths:
        if runs and abs(x - runs[-1][-1] - step) < 1e-6:
            runs[-1].append(x)
        else:
            runs.append([x])
    if len(runs) > 1 and runs[0][0] == 0.0 and abs(runs[-1][-1] + step - 360.0) < 1e-6:
        runs[0] = runs.pop() + runs[0]
    return ", ".join(f"{r[0]:g}°–{r[-1]:g}°" if len(r) > 1 else f"{r[0]:g}°" for r in runs)


def azimuth_note(circumference: dict[str, Any] | None) -> str:
    """For a design whose track moves differently around the bowl (``circumference`` of
    its analysis: unequal stacks or a base), how far Γ ranges around the track, after
    "at azimuth 0°, ": the feed is simulated with the track motion there, and differs
    elsewhere (a slide at 0° beside a Parts section saying parts hop had read as a
    contradiction). "" for a symmetric design."""
    if circumference is None:
        return ""
    return f"{circumference['throw_min']:.3f} to {circumference['throw_max']:.3f} around the track: the feed differs elsewhere"


def feed_lines(feed: dict[str, Any], design: Design, circumference: dict[str, Any] | None = None) -> list[str]:
    """Lines of the ``vbf analyze`` report for the feed section; ``circumference`` is
    the analysis's (None for a symmetric design), for :func:`azimuth_note`."""
    p = {k: float(design[f"part.{k}"]) for k in ("mu_static", "mu_kinetic", "restitution", "length", "gap")}
    where = " at azimuth 0°" if circumference is not None else ""
    if "error" in feed:
        return ["", f"Feed{where} (part μs {p['mu_static']:g}, μk {p['mu_kinetic']:g}): not simulated: {feed['error']}"]
    note = azimuth_note(circumference)
    return [
        "",
        f"Feed{where} (part μs {p['mu_static']:g}, μk {p['mu_kinetic']:g}, e {p['restitution']:g}, "
        f"length {p['length'] * 1e3:g} mm, gap {p['gap'] * 1e3:g} mm)",
        *(["  feed velocity                 none: the part slides down the slope ever faster (μk < |tan θt|)"] if feed["regime"] == "runaway" else [
            f"  feed velocity           {feed['velocity_mm_s']:10.3f} mm/s ({'up' if feed['velocity_mm_s'] >= 0 else 'DOWN'} the track)",
            f"  parts per minute        {feed['parts_per_minute']:10.1f}",
        ]),
        f"  regime                  {feed['regime']:>10}",
        f"  sliding / in flight     {100 * feed['slide_fraction']:9.1f} % / {100 * feed['flight_fraction']:.1f} % of the time"
        f" (backward {100 * feed['backward_fraction']:.1f} %)",
        *([f"  throw number Γ          {circumference['throw_number'][0]:10.3f}  at azimuth 0°, {note}"] if note and circumference is not None else []),
        *(_around_summary(feed["around"]) if "around" in feed else []),
    ]


def _around_summary(a: dict[str, Any]) -> list[str]:
    """The Feed section's lines for the feed around the track (``vbf feed --around``)."""
    n, stalls = a["points"], a["stalls_deg"]
    if stalls:
        return [f"  around the track        {stalls_note(stalls, n)} ({n} azimuths; vbf feed --around)"]
    return [
        f"  around the track        {a['min_velocity_mm_s']:10.3f} mm/s at its slowest ({a['min_azimuth_deg']:g}°), {a['max_velocity_mm_s']:.3f} at its fastest;"
        f" {a['parts_per_minute']:.1f} parts per minute through the slowest section"
    ]


def _number(x: Any) -> str:
    """A schema value as a design file writes it (counts as integers)."""
    if isinstance(x, float):
        return f"{x:g}"
    return str(x)


def _default_text(e: dict[str, Any]) -> str:
    d = e["default"]
    if d is None:
        return "optional" if e["optional"] else "required"
    if isinstance(d, str) and d.startswith("= "):
        return f"as {d[2:]}"
    return f'"{d}"' if isinstance(d, str) else _number(d)


def _plausible_text(e: dict[str, Any]) -> str:
    p = e["plausible"]
    return "" if p is None else f"{_number(p[0])} to {_number(p[1])}"


#: How a schema table reads in the docs: its heading, by the schema's table name.
_TABLES = {
    "bowl": "[bowl]", "springs": "[springs]", "springs.leaf": "[springs.leaf]", "drive": "[drive]", "part": "[part] (optional)",
    "springs.stack[i]": "[[springs.stack]] (optional, one entry per stack)", "springs.stack[i].leaf": "[[springs.stack]] leaf overrides",
    "base": "[base] (optional)", "base.feet": "[base.feet]",
}


def schema_table(entries: list[dict[str, Any]], markdown: bool = False) -> str:
    """The design file's keys as a table, from :func:`vbf.schema`: key, unit, default,
    domain, plausible range, meaning. ``markdown`` for docs/design-keys.md (generated:
    ``vbf design --keys --markdown``), else aligned text for the terminal."""
    rows = [(e["key"], e["unit"] or "–", _default_text(e), e["domain"], _plausible_text(e), e["doc"], e["table"]) for e in entries]
    if markdown:
        lines = [
            "# The design file's keys",
            "",
            "Generated from the core's schema (`crates/vbf-core/src/schema.rs`) by `vbf design --keys --markdown`;",
            "`tests/test_docs.py` checks that this file is current. SI units, degrees and Hz where the key's",
            "name says so. *Plausible* is where a real feeder's value lies: a value outside it is accepted, and",
            "warned of where a unit slip explains it (a value in mm, g, GPa or MPa that lands inside once",
            "converted). A `[[springs.stack]]` entry's keys are written `springs.stack[i].…` (0-based `i`).",
        ]
        table = None
        for key, unit, default, domain, plausible, doc, group in rows:
            if group.startswith("tolerances."):
                group = "tolerances"
            heading = _TABLES.get(group, "[tolerances] (optional: `normal` = σ or `uniform` = half-width)")
            if heading != table:
                lines += ["", f"## {heading}", "", "| key | unit | default | domain | plausible | meaning |", "|---|---|---|---|---|---|"]
                table = heading
            cell = lambda s: s.replace("|", "\\|")  # noqa: E731
            lines.append(f"| `{key}` | {cell(unit)} | {cell(default)} | {cell(domain)} | {cell(plausible)} | {cell(doc)} |")
        return "\n".join(lines) + "\n"
    width = [max(len(r[i]) for r in rows) for i in range(5)]
    head = ("key", "unit", "default", "domain", "plausible")
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, width)) + "  meaning"]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r[:5], width)) + "  " + r[5] for r in rows]
    return "\n".join(lines)
