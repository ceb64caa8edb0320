"""The docs that are generated from the code are current."""

from __future__ import annotations

from pathlib import Path

import vbf
from vbf.report import schema_table

ROOT = Path(__file__).resolve().parents[1]


def test_the_key_table_of_the_docs_is_the_schema_s() -> None:
    """docs/design-keys.md is `vbf design --keys --markdown`: regenerate it with that
    command when the schema changes."""
    assert (ROOT / "docs/design-keys.md").read_text(encoding="utf-8") == schema_table(vbf.schema(), markdown=True)


def test_every_key_of_the_schema_is_in_the_table_once() -> None:
    text = (ROOT / "docs/design-keys.md").read_text(encoding="utf-8")
    for entry in vbf.schema():
        assert text.count(f"| `{entry['key']}` |") == 1, entry["key"]
