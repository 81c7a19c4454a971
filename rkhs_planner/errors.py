"""Errors raised for bad input: the CLI turns them into a one-line reason."""


class PlanningInputError(ValueError):
    """A problem, scene, request or option that cannot be planned as given."""
