"""Tables of the experiments: one list of row dicts → CSV and Markdown (numbers to a fixed precision)."""

from __future__ import annotations

import csv
from pathlib import Path

from foundation.output_file import atomic_path


def _cell(v, digits: int) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def write_table_csv(rows: list[dict], keys: list[str], path: Path, digits: int = 4) -> Path:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if r.get(k) is None else _cell(r[k], digits) for k in keys})
    return path


def markdown_table(rows: list[dict], keys: list[str], headers: list[str] | None = None, digits: int = 3) -> str:
    headers = headers or keys
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_cell(r.get(k), digits) for k in keys) + " |" for r in rows]
    return "\n".join(lines)
