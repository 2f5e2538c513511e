"""How every benchmark keeps its numbers: a CSV of its rows and a JSON of how they were made.

Both are written atomically beside each other (``out`` and ``out`` with ``.json``); the JSON
holds the script, its arguments, the machine and library versions, and what the benchmark adds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hrl.engine import disk, machines


def write(out: str | Path, rows: list[dict], columns, script: str, argv=None, decimals: int = 4,
          **manifest) -> None:
    """Writes ``rows`` (``columns`` of each, floats to ``decimals``) and their manifest."""
    out = Path(out)
    lines = [",".join(columns)] + [",".join(f"{r[c]:.{decimals}f}" if isinstance(r[c], float)
                                            else str(r[c]) for c in columns) for r in rows]
    disk.atomic_write(out, lambda p: p.write_text("\n".join(lines) + "\n"))
    record = dict(script=script, argv=sys.argv[1:] if argv is None else argv,
                  **machines.environment(), **manifest)
    disk.atomic_write(out.with_suffix(".json"),
                       lambda p: p.write_text(json.dumps(record, indent=2) + "\n"))
    print(f"\nwrote {out} and {out.with_suffix('.json')}")
