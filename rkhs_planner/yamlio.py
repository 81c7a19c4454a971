"""Reading YAML input files with errors that name the file and the fault."""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import PlanningInputError


def read_yaml(path: str | Path, what: str):
    """Parse a YAML file; unreadable or malformed files raise PlanningInputError."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except OSError as exc:
        raise PlanningInputError(f"cannot read {what} file {path}: {exc.strerror}") from exc
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise PlanningInputError(f"{what} file {path} is not valid YAML: {exc}") from exc
