"""Rewrite a sweep's summary.md and times.png from its records.csv (no planning).

python scripts/summarize_mbm.py docs/mbm
"""

from __future__ import annotations

import csv
import dataclasses
import sys
from pathlib import Path

from rkhs_planner.benchmark import Record, overview, plot_times, summary


def read_records(path: Path) -> list[Record]:
    """The records of a records.csv, each field converted to its declared type."""
    types = {f.name: f.type for f in dataclasses.fields(Record)}
    out = []
    for row in csv.DictReader(path.open()):
        values = {}
        for name, text in row.items():
            kind = types.get(name)
            if kind is None:
                continue
            values[name] = {"float": float, "int": int}.get(kind, str)(text) if text != "" else text
        out.append(Record(**values))
    return out


def main(argv: list[str] | None = None) -> int:
    folder = Path((argv or sys.argv[1:])[0])
    records = read_records(folder / "records.csv")
    table = overview(records) + "\n\n" + summary(records)
    (folder / "summary.md").write_text(table + "\n")
    plot_times(records, folder / "times.png")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
