"""Reading YAML input files with errors that name the file and the fault."""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import PlanningInputError
from .settings import MAX_FILE_BYTES as MAX_BYTES

# libyaml's parser where PyYAML was built with it: the same documents, about ten times
# faster than the pure-Python one (a MotionBenchMaker scene of 0.2 MB: see read_yaml).
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def known_fields(spec: dict, fields: frozenset, what: str) -> None:
    """PlanningInputError naming the keys of a parsed mapping outside `fields` (a typo or
    another format, which would otherwise be ignored)."""
    unknown = sorted(str(k) for k in spec if str(k) not in fields)
    if unknown:
        raise PlanningInputError(
            f"{what} has unknown field(s) {', '.join(map(repr, unknown))} (known: "
            f"{', '.join(sorted(fields))})"
        )


def read_yaml(path: str | Path, what: str):
    """Parse a YAML file; unreadable, oversized (MAX_BYTES) or malformed files raise
    PlanningInputError with one line that names the file and where it is malformed."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise PlanningInputError(f"cannot read {what} file {path}: {exc.strerror}") from exc
    if len(data) > MAX_BYTES:
        raise PlanningInputError(
            f"{what} file {path} is larger than {MAX_BYTES // 2**20} MB; refused"
        )
    try:
        return yaml.load(data.decode("utf-8"), Loader=_LOADER)
    except UnicodeDecodeError as exc:
        raise PlanningInputError(f"{what} file {path} is not UTF-8 text: {exc.reason}") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise PlanningInputError(f"{what} file {path} is not valid YAML{where}: {problem}") from exc
