"""Certified timing: a plan timed and the timed samples, as written, certified again."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..settings import TIMED_DEVIATIONS
from ..threads import one_blas_thread
from .parameterize import time_parameterize
from .timed import TimedTrajectory

if TYPE_CHECKING:
    from ..result import PlanResult


@dataclass(frozen=True)
class CertifiedTiming:
    """A timed trajectory whose samples, as written (linear in between), passed the
    collision certificate and the limit check; `certificate` is that check's report and
    `result` the plan whose path was timed (the refined one or, where the plan's own path
    times shorter, the plan before refinement)."""

    timed: TimedTrajectory
    certificate: object  # validation.ValidationReport of the timed samples
    result: PlanResult | None = None


@one_blas_thread
def certified_timing(problem, result: PlanResult, checker=None) -> CertifiedTiming:
    """Time a successful plan under its problem's limits (`Problem.timing_limits`) and certify
    what is written: the timed samples, as a polyline, by the same certificate as the plan.
    Where the timed path (within `max_deviation` of the planned one) is not certified, it
    is fitted closer, each of TIMED_DEVIATIONS in turn; RuntimeError if none is certified.

    A refined plan (`refine.shorten`) is timed both refined and as it was before, and the
    shorter motion is kept (the one before where the refined one does not time within
    its certificate), so refinement never lengthens the motion or loses a success."""
    from ..validation import CollisionChecker

    if not result.success:
        raise RuntimeError("only a successful plan is timed")
    checker = checker or CollisionChecker(problem.robot, problem.scene)
    refinement = result.refinement
    if refinement is None or refinement.original is result.trajectory:
        return _certified_timing(problem, result, checker)
    try:
        done = _certified_timing(problem, result, checker)
    except RuntimeError:  # the refined path does not time within its certificate
        done = None
    try:
        before = _certified_timing(problem, result, checker, refinement.original)
    except RuntimeError:
        if done is None:
            raise
        return done
    if done is not None and done.timed.duration <= before.timed.duration:
        return done
    kept = dataclasses.replace(
        result,
        trajectory=refinement.original,
        validation=refinement.original_validation,
        refinement=dataclasses.replace(
            refinement, factor=1.0, proxy_duration_s=refinement.proxy_duration_before_s,
            shortcut=False, repaired=False, joint_factors=None, redrawn=False,
        ),
    )  # fmt: skip
    return dataclasses.replace(before, result=kept)


def _certified_timing(problem, result: PlanResult, checker, path=None) -> CertifiedTiming:
    from ..sampling import PolylineTrajectory

    reference = result.validation
    if path is not None and path is not result.trajectory:
        reference = result.refinement.original_validation
    path = result.trajectory if path is None else path
    ends = problem.ends(path)
    if isinstance(path, PolylineTrajectory):  # a sampling planner's path: its vertices
        path = path.coeffs
    limits = problem.timing_limits()
    reason = ""
    for deviation in TIMED_DEVIATIONS:
        timed = time_parameterize(path, *limits, max_deviation=deviation)
        t = timed.times / max(timed.duration, 1e-12)
        Q = timed.positions
        if len(Q) == 1:
            Q, t = np.vstack([Q, Q]), np.array([0.0, 1.0])
        report = checker.check_path(t, Q, *ends, reference=reference)
        if report.ok:
            return CertifiedTiming(timed, report, result)
        reason = report.reason
    raise RuntimeError(f"the timed trajectory is not certified: {reason}")
