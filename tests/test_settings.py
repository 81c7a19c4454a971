"""`rkhs_planner.settings` is the one place of the tuned constants, and what it documents is
what the modules use."""

import ast
import importlib
import numbers
from pathlib import Path

import numpy as np

from rkhs_planner import settings
from rkhs_planner.refine import RefineOptions

PACKAGE = Path(settings.__file__).parent
# numbers a module may define itself: facts, definitions and presentation (settings'
# docstring says why); the paper's planar robots and the drawing modules are not searched
LEFT_IN_PLACE = {
    "robot": {"DEFAULT_FINGER", "PANDA_ACCELERATION_LIMIT", "PANDA_JERK_LIMIT"},
    "attached": {"HELD_COLOR"},
    "tasks": {"YAWS"},
    "timing.parameterize": {"DEFAULT_DT"},
    "timing.spline_fit": {"DEGREE"},
    "timing.timed": {"MAX_ORDER"},
    "benchmark": {"OVERRUN"},
    "cli": {"PROGRESS_AFTER", "LOADING_EVERY"},
    "progress": {"NOT_A_TERMINAL_INTERVAL"},
    "plots": {"SAMPLES"},
}
# the paper's experiments and robots are protocols of their own, the playback presentation
NOT_SEARCHED = ("settings", "planar", "experiments", "visualize")


def _is_number(value) -> bool:
    if isinstance(value, tuple | np.ndarray):
        return len(value) > 0 and all(_is_number(v) for v in value)
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _modules():
    """(dotted name below the package, module, its syntax tree) of every searched module."""
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        name = ".".join(parts)
        if parts and not name.startswith(NOT_SEARCHED):
            module = importlib.import_module(f"rkhs_planner.{name}")
            yield name, module, ast.parse(path.read_text())


def test_every_setting_is_a_positive_number_or_a_tuple_of_them():
    public = {k: v for k, v in vars(settings).items() if not k.startswith("_")}
    assert len(public) > 50
    for name, value in public.items():
        values = value if isinstance(value, tuple) else (value,)
        assert name.isupper() and _is_number(value), name
        assert all(np.isfinite(v) and v > 0 for v in values), name


def test_modules_use_the_settings_and_define_no_tuned_number_of_their_own():
    used = set()
    for name, module, tree in _modules():
        for node in tree.body:
            if isinstance(node, ast.ImportFrom) and node.module == "settings" and node.level:
                for alias in node.names:
                    local = getattr(module, alias.asname or alias.name)
                    assert local is getattr(settings, alias.name), (name, alias.name)
                    used.add(alias.name)
            targets = node.targets if isinstance(node, ast.Assign) else []
            for target in targets:
                own = target.id if isinstance(target, ast.Name) else "_"
                if own.isupper() and not own.startswith("_"):
                    value = getattr(module, own)
                    assert not _is_number(value) or own in LEFT_IN_PLACE.get(name, ()), (name, own)
    assert used == {k for k in vars(settings) if not k.startswith("_")}


def test_public_names_and_option_defaults_are_the_settings():
    from rkhs_planner import kernels, multistart, sphere_rrt, timing

    assert timing.LIMIT_TOL is settings.TIMING_LIMIT_TOL
    assert timing.DEFAULT_MAX_DEVIATION is settings.DEFAULT_MAX_DEVIATION
    assert timing.TIMED_DEVIATIONS is settings.TIMED_DEVIATIONS
    assert timing.TIMED_DEVIATIONS[0] == settings.DEFAULT_MAX_DEVIATION
    assert multistart.RRT_TIME is settings.RRT_TIME
    assert kernels.VECTOR_APPLY == settings.VECTOR_APPLY
    assert sphere_rrt.RELAX is settings.RELAX
    assert sphere_rrt.RELAXED_SHRINK is settings.RELAXED_SHRINK
    options = RefineOptions()
    assert options.detour == settings.DETOUR
    assert options.shortcut_iterations == settings.SHORTCUT_ITERATIONS
