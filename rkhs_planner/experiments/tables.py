"""What the experiments write: tables of our numbers beside the paper's, the raw numbers
as JSON, and the index README that gathers the tables."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..optimizer import PlannerOptions
from .stats import direction_note, fmt_means, similar, t_agrees

COLUMNS = ("Quantity", "Paper", "Ours", "Agrees", "Explanation")
NO_STEP_NOTE = (
    "In {}/{} scenes the straight line is clear of the margin at every sample, so every "
    "method keeps it there."
)
NOTES_BEGIN = "<!-- notes: written by hand, kept when the tables are regenerated -->"
NOTES_END = "<!-- /notes -->"


@dataclass
class Row:
    """One table row; `ok` None means the paper gives no number to agree with."""

    quantity: str
    paper: str
    ours: str
    ok: bool | None
    why: str = ""  # shown when the row disagrees (or as a note when ok is None)

    def cells(self) -> list[str]:
        """The five cells, the explanation only where the row does not agree."""
        word = "—" if self.ok is None else ("agrees" if self.ok else "disagrees")
        why = "" if self.ok else self.why
        return [self.quantity, self.paper, self.ours, word, why]


@dataclass(frozen=True)
class Claim:
    """A claim of the paper tested by a paired test over scenes: 'a lower (sign -1) /
    higher (+1) than b, p < alpha', or 'similar' (sign 0: p >= 0.05). `smoothness` names
    the claim in the summary of the paper's smoothness claims ("" for other claims)."""

    quantity: str
    paper: str
    sign: int
    alpha: float = 0.05
    digits: int = 2
    smoothness: str = ""

    def holds(self, test: dict) -> bool:
        """Whether the test supports the claim."""
        return similar(test) if self.sign == 0 else t_agrees(test, self.sign, self.alpha)

    def row(self, test: dict, tag: str, why: str = "") -> Row:
        """The claim's row (quantity followed by `tag`); without `why`, a disagreement is
        explained by its direction, its evidence or its significance."""
        if not why and self.sign:
            why = direction_note(test, self.sign)
        elif not why:
            why = f"The two differ at the 5% level (p = {test['p']:.2g})."
        quantity = f"{self.quantity}, {tag}" if tag else self.quantity
        return Row(quantity, self.paper, fmt_means(test, self.digits), self.holds(test), why)


def claims_summary(tested: Sequence[tuple[str, Row]]) -> str:
    """Which of the named claims among (name, row) hold and which do not (rows without a
    name are left out)."""
    held = [name for name, r in tested if name and r.ok]
    failed = [name for name, r in tested if name and not r.ok]
    return f"hold: {'; '.join(held) or 'none'}. Do not hold: {'; '.join(failed) or 'none'}."


def table(rows: Sequence[Row]) -> str:
    """The rows as a markdown table."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for row in rows:
        cells = [c.replace("|", "/").replace("\n", " ") for c in row.cells()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def to_jsonable(x):
    """Arrays, tuples and numpy scalars as JSON values; floats to 6 significant digits,
    non-finite ones as null."""
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, np.generic):
        return to_jsonable(x.item())
    if isinstance(x, float):
        return float(f"{x:.6g}") if np.isfinite(x) else None
    return x


def write_outputs(out: Path, name: str, title: str, intro: str, rows, notes: str, data) -> str:
    """Write NAME.md (title, intro, table, notes, figure) and NAME.json; returns the
    markdown."""
    parts = [f"## {title}", intro.strip(), table(rows), notes.strip(), f"![{name}]({name}.png)"]
    md = "\n\n".join(p for p in parts if p) + "\n"
    (out / f"{name}.md").write_text(md)
    (out / f"{name}.json").write_text(json.dumps(to_jsonable(data), indent=1) + "\n")
    return md


def kept_notes(readme: Path) -> str:
    """The hand-written block of an existing index (between NOTES_BEGIN and NOTES_END,
    markers included), or an empty string."""
    if not readme.exists():
        return ""
    text = readme.read_text()
    start, end = text.find(NOTES_BEGIN), text.find(NOTES_END)
    if start < 0 or end < start:
        return ""
    return text[start : end + len(NOTES_END)] + "\n"


def write_index(out: Path, names: Sequence[str], command: str) -> None:
    """README.md: the command, the kept hand-written notes, and the table of every
    experiment in `names` found in the directory."""
    readme = out / "README.md"
    parts = [(out / f"{n}.md").read_text() for n in names if (out / f"{n}.md").exists()]
    head = (
        "# The paper's experiments, reproduced\n\n"
        f"Last written by `{command}`. Each section sets our numbers beside the paper's; no "
        "parameter was tuned to make them agree.\n"
    )
    notes = kept_notes(readme)
    readme.write_text(head + "\n" + (notes + "\n" if notes else "") + "\n".join(parts))


def scene_seeds(seed: int, n: int) -> list[int]:
    """The random scene seeds of a sweep: seed, seed + 1, ..."""
    return list(range(seed, seed + n))


def describe_seeds(seeds: Sequence[int]) -> str:
    """'random_scene(first) … random_scene(last)'."""
    return f"random_scene({seeds[0]}) … random_scene({seeds[-1]})" if seeds else "none"


def options_text(options: PlannerOptions, name: str = "PlannerOptions") -> str:
    """The options that differ from the defaults, as a call."""
    default = PlannerOptions()
    changed = {k: v for k, v in asdict(options).items() if getattr(default, k) != v}
    body = ", ".join(
        f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in changed.items()
    )
    return f"{name}({body})"
