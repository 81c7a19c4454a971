"""Errors raised for bad input: the CLI turns them into a one-line reason."""


class PlanningInputError(ValueError):
    """A problem, scene, request or option that cannot be planned as given."""


class PlanningTimeLimit(RuntimeError):
    """The time limit ran out before there was anything to plan to (a pose goal's IK found
    no collision-free solution in time): a failed plan, not bad input."""


class PlanningWarning(UserWarning):
    """Input that is planned, but not quite as written (the CLI prints it as one line)."""


def check_field_types(options) -> None:
    """Refuse a dataclass of settings whose fields do not have their declared types (an
    int field given 1.5 or True, a float field given "8"): PlanningInputError naming the
    field, instead of a TypeError deep inside the planner."""
    import dataclasses

    for f in dataclasses.fields(options):
        value, kind = getattr(options, f.name), str(f.type)
        number = isinstance(value, int | float) and not isinstance(value, bool)
        ok = {
            "int": isinstance(value, int) and not isinstance(value, bool),
            "float": number,
            "str": isinstance(value, str),
            "bool": isinstance(value, bool),
        }.get(kind.split("[")[0], True)
        if kind.startswith("tuple"):
            ok = isinstance(value, tuple | list) and all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in value
            )
        if not ok:
            name = type(options).__name__
            raise PlanningInputError(f"{name}.{f.name} must be of type {kind}, got {value!r}")
