"""Maintenance helper: set fields of catalog entries by id (keeps the printed text untouched).

    python tools/catalog_edit.py EDITS.json

EDITS.json maps an entry id to {field: value}; a value of null removes the field. Only single-line
fields can be replaced (printed, compare and context are never touched by this tool).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

CATALOG = Path(__file__).resolve().parent.parent / "proofs" / "errata" / "paper_catalog.toml"
PROTECTED = {"printed", "printed_cont", "compare", "context"}


def _toml_value(v: object) -> str:
    return json.dumps(v)  # strings and lists of strings are valid TOML in JSON spelling


def edit(edits: dict[str, dict[str, object]]) -> None:
    text = CATALOG.read_text()
    head, *blocks = text.split("\n[[entry]]\n")
    seen = set()
    for k, block in enumerate(blocks):
        m = re.match(r'id = "([^"]+)"', block)
        if not m or m.group(1) not in edits:
            continue
        eid = m.group(1)
        seen.add(eid)
        lines = block.split("\n")
        for field, value in edits[eid].items():
            if field in PROTECTED:
                raise SystemExit(f"{eid}: refusing to edit {field}")
            idx = next((i for i, ln in enumerate(lines) if re.match(rf"{field}\s*=", ln)), None)
            if value is None:
                if idx is not None:
                    del lines[idx]
                continue
            new = f"{field} = {_toml_value(value)}"
            if idx is None:
                lines.insert(1, new)
            else:
                lines[idx] = new
        blocks[k] = "\n".join(lines)
    missing = set(edits) - seen
    if missing:
        raise SystemExit(f"unknown ids: {sorted(missing)}")
    CATALOG.write_text("\n[[entry]]\n".join([head, *blocks]))


if __name__ == "__main__":
    edit(json.loads(Path(sys.argv[1]).read_text()))
