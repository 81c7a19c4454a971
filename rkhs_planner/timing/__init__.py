"""Timing: a planned path in seconds under joint velocity, acceleration and jerk limits.

From a path to a certified timed trajectory, in order:
- `spline_fit`: the path as a smooth quintic spline (a callable path fitted, a polyline's
  corners cut), within a deviation budget;
- `parameterize`: TOPP-RA's time-optimal scaling, a moving-average re-timing that bounds the
  jerk, and a uniform stretch onto the limits (`time_parameterize`);
- `timed`: the result, `TimedTrajectory`, and its JSON records;
- `certified`: a plan timed under its robot's limits with the timed samples certified again
  (`certified_timing`), which the benchmark, the CLI and the tasks use.
"""

from ..robot import PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT
from .certified import TIMED_DEVIATIONS, CertifiedTiming, certified_timing
from .parameterize import DEFAULT_DT, LIMIT_TOL, path_gridpoints, time_parameterize
from .spline_fit import (
    DEFAULT_MAX_DEVIATION,
    SplinePath,
    fit_callable,
    fit_polyline,
    polyline_distance,
)
from .timed import PeakRatios, TimedTrajectory, save_timed_json, timed_result_dict

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_MAX_DEVIATION",
    "LIMIT_TOL",
    "PANDA_ACCELERATION_LIMIT",
    "PANDA_JERK_LIMIT",
    "TIMED_DEVIATIONS",
    "CertifiedTiming",
    "PeakRatios",
    "SplinePath",
    "TimedTrajectory",
    "certified_timing",
    "fit_callable",
    "fit_polyline",
    "path_gridpoints",
    "polyline_distance",
    "save_timed_json",
    "time_parameterize",
    "timed_result_dict",
]
