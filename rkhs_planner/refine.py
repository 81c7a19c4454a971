"""Anytime motion-time refinement of a certified plan: shortcut or redraw a plan that
detours, then shrink the kernel expansion joint by joint, then as a whole.

A KernelTrajectory is the straight line plus a deformation f in the RKHS. Scaling f by a
factor r in [0, 1) is the gradient flow of the RKHS norm alone (the optimizer's own
`1 - beta / lambda` shrink, without the obstacle term): it keeps start and goal, keeps the
joint limits (every state is a convex combination of the plan's and the line's, both inside
the limit box), and pulls the path toward the line, which is the shortest in time unless an
obstacle is in the way. The smallest r whose motion is still certified is searched for
from r = 1 toward the line (FIRST_STEP), each candidate judged by the same certificate as
the plan. Candidates are compared by TOPP-RA's time-optimal duration under the velocity
and acceleration limits (`optimal_duration`, a proxy for the jerk-limited timed motion),
and only one faster than the best so far is certified; the velocity limits alone
(`velocity_duration`) miss what a bend costs in acceleration and call most shrinks no
gain.

The uniform shrink stops at the first obstacle, while a joint that does not take the
path past it (a wrist turned on the way) may bend for nothing and, being the slowest
along the path, set its duration. So the joint-wise shrink (`_joint_shrunk`) comes first:
joint d's deformation alone is scaled, f_d -> r_d f_d (`KernelTrajectory.joint_scaled`),
r_d = 0 first, then bisected toward the largest factor refused; each round certifies the
joint whose next factor the proxy finds fastest. Every coordinate is still a convex
combination of the plan's and the line's, so the joint limits hold as for the uniform
shrink, which then runs on its result.

Before the shrinks, a plan that detours (DETOUR) has its path shortcut as the sphere
sampler shortcuts its own (`sphere_rrt.shortcut_path`: compiled, on the relaxed spheres,
no mesh query), refitted in the kernel and optimized until certified (`shortcut_refit`),
kept where TOPP-RA finds it faster; one that detours even then takes a new way where it is
faster (`redrawn`: another draw of the sphere sampler, refitted, optimized and certified):
the sampler's draws on one problem differ by about 12% in length, and a detour is mostly
the way a draw found. That draw (compiled, no mesh query, the same path in any thread)
starts on the other core as soon as the plan is found to detour, while the shortcut is
refitted (`redraws_of`, `sphere_rrt.SphereDraws`); it is halted if the shortcut leaves no
detour. Side by side on all 417 sample problems, one process each, every motion the same:
30.1 -> 29.0 s of planning in all, 0.977-0.986 of the time per problem at the median of
the plans won by a last resort, whose refinements draw. Whichever way is kept is then
shrunk, joint by joint and as a whole.
Shrinking only the way kept, not also the ways it replaces, gave on all 417 sample
problems (one warm process, the old order beside it) mean motions 1.5449 s against 1.5477
on the tuning classes for 26.2 against 28.7 ms of mean refinement, and 1.6184 against
1.6203 s for 45.8 against 54.3 ms on the checking classes: a shortcut of the unshrunk plan
is no worse, and no certificates go to a path then dropped.

The uniform shrink stops at the first obstacle, although most of the deformation could go
further. The repair (`repaired`, off by default: `RefineOptions.repair_iterations`) then
shrinks past it (REFINE_REPAIR_SHRINK) and lets the optimizer push only the parts that
now collide back out, its norm term still pulling toward the line: kept where it is
certified and TOPP-RA finds it faster.

The search is decided by numbers of certificates and iterations, not by wall time, so a
seeded plan stays deterministic; a time limit only cuts it short, and then the best
certified trajectory so far is kept. Timing (`timing.certified_timing`) then times both
the refined and the original path and keeps the shorter motion.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass

import numpy as np

from .errors import PlanningInputError
from .optimizer.clock import is_past
from .optimizer.constraints import meet_ends
from .result import PlanResult
from .settings import (
    DETOUR,
    PROXY_GRIDPOINTS,
    PROXY_SAMPLES,
    REDRAW_SAMPLES,
    REDRAW_SEED,
    REFINE_REPAIR_SHRINK,
    REFIT_VIA,
    SHORTCUT_ITERATIONS,
)
from .settings import SHRINK_FIRST_STEP as FIRST_STEP
from .settings import SHRINK_RESOLUTION as RESOLUTION
from .threads import one_blas_thread
from .timing.reachability import path_velocities, rest_to_rest_duration
from .trajectory import KernelTrajectory


@dataclass(frozen=True)
class RefineOptions:
    """`candidates`: most certificates spent on the search over the shrink factor r (see
    FIRST_STEP); `min_gain`: a candidate is certified only if the proxy calls it at least
    this much faster (relative) than the best so far, and replaces the plan only then.

    The rule: a millisecond of planning counts as one of motion (the user waits for
    both). Set when a certificate cost 10-15 ms (1% of a 1.5 s motion is 15 ms); measured
    again now that one costs 2-4 ms at the median, every 3rd problem, one warm process
    (`scripts/bench_refine.py --vary min_gain=0.005,0.01,0.02,0.04`, docs/mbm/levers.md): on
    the tuning classes 0.005 cost 8.9 ms at the median for motions 4.45% shorter on
    average, 0.01 7.0 ms for 4.31%, 0.02 7.2 ms for 4.12%, 0.04 4.5 ms for 3.41%; on the
    checking classes 10.0 ms for 4.12%, 8.8 ms for 4.10%, 7.6 ms for 3.61%, 6.6 ms for
    2.66%. Against 0.01 on the tuning classes (1.5 s motions), 0.005 trades 1.9 ms more
    planning for 2.1 ms less motion (a wash), 0.02 saves no planning for 2.9 ms more
    motion, 0.04 2.5 ms for 13.5 ms: 0.01 stays (a promised gain is often not realized:
    the candidate fails, or the timing gives back less than the proxy said). Again with
    the compiled shortcut (`sphere_rrt.shortcut_path`), the same command: on the tuning
    classes 0.005 costs 1.8 ms more than 0.01 for motions 0.13% shorter (2 ms), 0.02 0.2
    ms less for 0.21% longer (3 ms), 0.04 3.2 ms less for 0.92% longer (14 ms): 0.01 stays.
    Once more with the faster verdicts (`settings.VERDICT_STRIDE`) and workspace cost: on
    the tuning classes 0.005 costs 1.7 ms more for 0.13% shorter (2 ms of motion), 0.02
    0.7 ms less for 0.21% longer (3 ms), 0.04 2.9 ms less for 0.92% longer (14 ms): 0.01
    stays.

    Once more with the joint-wise shrink (`--vary min_gain=0.005,0.01,0.02`): on the
    tuning classes 0.005 costs 3.3 ms more than 0.01 for motions 0.13% shorter (2 ms), 0.02
    4.0 ms less for 0.31% longer (4.7 ms); on the checking classes 0.02 saves 5.6 ms for
    0.70% (10.7 ms): 0.01 stays.

    `joint_candidates`: most certificates spent on the joint-wise shrink (`_joint_shrunk`),
    which runs before the uniform one; 0 turns it off. Every 3rd problem, one warm
    process (`scripts/bench_refine.py --vary joint_candidates=0,2,4,8,12`,
    docs/mbm/levers.md): on the tuning classes motions 0.9486 of the first plan's on
    average with 0 (5.4 ms at the median), 0.9414 with 2 (8.5 ms), 0.9402 with 4 (10.9
    ms), 0.9377 with 8 (12.5 ms), 0.9386 with 12 (12.6 ms). By the rule above (1.5 s
    motions), 8 gives 16 ms less motion than 0 for 7.1 ms more planning, 3.8 ms less than
    4 for 1.6 ms more: 8. The checking classes agree: 0.9569 (7.7 ms), 0.9436 (11.3),
    0.9376 (13.9), 0.9332 (16.8), 0.9265 (17.3). Applied after the uniform shrink instead
    of before, 4 certificates gave the same on the tuning classes (0.9403 against 0.9402)
    and less on the checking classes (0.9403 against 0.9376). With it, the uniform
    shrink's `candidates` 1, 2 and 3 gave 0.9398, 0.9378 and 0.9377 for 12.0, 12.9 and
    12.9 ms (checking 0.9384, 0.9347, 0.9332): 3 stays.

    `repair_iterations` > 0 adds the repair (`repaired`). Every 3rd problem, one warm
    process, the same command (4 iterations, its default): 5.3 ms more at the median for
    motions 0.35% shorter on average on the tuning classes (5.2 ms of motion), 6.0 ms for
    0.49% (7.2 ms) on the checking classes; a wash by the rule above, so it stays off by
    default (when first measured, 4 iterations cost 9.0 ms for 0.51% on the tuning classes).
    After the joint-wise shrink: 1.8 ms more for 0.08% (1.2 ms of motion) on the tuning
    classes, 3.3 ms for 0.09% on the checking classes: it stays off.
    `scripts/bench_refine.py --repair N` measures it.

    `redraws`: new sphere-sampler paths for a plan that still detours after the shortcut
    (`redrawn`); 0 turns it off. Measured when it came after the shrinks, every 3rd problem,
    one warm process (`scripts/bench_refine.py --vary redraws=1,2,3`): on the tuning classes
    the mean motion was 1.5758 s with none, 1.5646 with 1, 1.5630 with 2 and 3, for a mean
    refinement cost of 20.3, 22.1, 24.2 and 25.8 ms (the median, 14.5 ms, the same: a plan
    near the median does not detour). By the rule above, 1 gives 11.2 ms less motion for 1.8
    ms more planning, 2 12.8 ms for 3.9 ms: 1. The checking classes: 1.5829 s (25.3 ms),
    1.5630 (33.2), 1.5630 (40.1), 1.5306 (49.3), their cage paths more varied: 1 gains there
    too.
    On all 417 problems (`--every 1 --vary redraws=0 --vary redraw_samples=256,512`,
    docs/mbm/levers.md): tuning classes 1.5621 s with none against 1.5520 with one, for
    21.5 against 25.4 ms of mean refinement (10.1 ms less motion for 3.9 ms more planning);
    checking 1.6625 against 1.6294, 35.7 against 45.4 ms (33 for 9.7). `redraw_samples` (the
    draw's samples, at most; settings.REDRAW_SAMPLES) 256 and 512 gave 1.5553 and 1.5549 s
    for 23.2 and 23.5 ms on the tuning classes (checking 1.6495 and 1.6434 for 39.4 and 39.1):
    2048 gains 2.9 ms of motion over 512 for 1.9 ms of planning there, 14 for 6.3 on the
    checking classes, so it stays. Once the new way's run was judged by the meshes within
    its shrink (`_optimized`'s `grazes`), every 2nd problem (`--every 2 --vary
    redraws=2`): 2 gave 1.3 ms less mean motion for 2.7 ms more mean refinement on the
    tuning classes, 5.4 ms for 10.9 ms on the checking ones: 1 stays."""

    candidates: int = 3  # certificates of the shrink search, at most (see above)
    min_gain: float = 0.01  # relative proxy gain a candidate must promise (see above)
    detour: float = DETOUR  # ratio: plans detouring more are shortcut (settings.DETOUR)
    shortcut_iterations: int = SHORTCUT_ITERATIONS  # of the shortcut's refit, at most
    repair_iterations: int = 0  # of the repair, at most (0: none; see above)
    joint_candidates: int = 8  # certificates of the joint-wise shrink, at most (see above)
    redraws: int = 1  # new sphere-sampler paths for a plan that detours (see above)
    redraw_samples: int = REDRAW_SAMPLES  # samples of each, at most (settings.REDRAW_SAMPLES)

    def __post_init__(self):
        if isinstance(self.candidates, bool) or not isinstance(self.candidates, int):
            raise PlanningInputError(f"candidates must be an integer, got {self.candidates!r}")
        for name in ("shortcut_iterations", "repair_iterations", "joint_candidates", "redraws",
                     "redraw_samples"):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise PlanningInputError(f"{name} must be an integer, got {value!r}")
        if (
            self.candidates < 0
            or not 0.0 <= self.min_gain < 1.0
            or not self.detour >= 1.0
            or self.shortcut_iterations < 0
            or self.repair_iterations < 0
            or self.joint_candidates < 0
            or self.redraws < 0
            or self.redraw_samples < 1
        ):
            raise PlanningInputError(
                f"impossible refine settings: candidates={self.candidates}, "
                f"min_gain={self.min_gain}, detour={self.detour}, shortcut_iterations="
                f"{self.shortcut_iterations}, repair_iterations={self.repair_iterations}, "
                f"joint_candidates={self.joint_candidates}, redraws={self.redraws}, "
                f"redraw_samples={self.redraw_samples} (need candidates >= 0, 0 <= min_gain "
                "< 1, detour >= 1, shortcut_iterations >= 0, repair_iterations >= 0, "
                "joint_candidates >= 0, redraws >= 0, redraw_samples >= 1)"
            )


@dataclass(frozen=True)
class Refinement:
    """What `shorten` did: the uniform shrink factor kept (1.0: none) after the joint-wise
    shrink's factors (`joint_factors`; None: none certified), both of the path kept (the
    refitted shortcut where `shortcut`, the new path where `redrawn`), the proxy durations
    (s) before and after, the certificates the shrinks spent, whether the time limit cut the
    search, and the plan's own trajectory and report (`timing.certified_timing` times it too
    and keeps the shorter motion)."""

    factor: float
    proxy_duration_before_s: float
    proxy_duration_s: float
    certificates: int
    cut_by_time_limit: bool
    original: KernelTrajectory
    original_validation: object  # the plan's validation.ValidationReport
    shortcut: bool = False  # the path was shortcut and refitted (DETOUR), then shrunk
    repaired: bool = False  # then shrunk past an obstacle and optimized out of it (`repaired`)
    joint_factors: tuple[float, ...] | None = None  # the joint-wise shrink's (`_joint_shrunk`)
    redrawn: bool = False  # a new sphere-sampler path replaced the plan's way (`redrawn`)

    def to_dict(self) -> dict:
        """The figures, without the plan's own trajectory and report."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if not f.name.startswith("original")
        }


def _shrunk(
    problem,
    traj: KernelTrajectory,
    duration: float,
    report,
    options: RefineOptions,
    checker,
    deadline,
    witnesses: list,
):
    """The uniform shrink of traj, whose proxy duration is `duration` (FIRST_STEP): (factor, proxy
    duration, trajectory, report, certificates spent, cut by the deadline); factor 1.0 and
    traj itself where no
    candidate is certified and faster. A candidate is certified only if its proxy beats
    the best so far by `min_gain` (else the search moves on toward the line, without a
    certificate), and none is if even the line does not beat the plan. A candidate meets
    start and goal exactly, as the optimizer's iterates do (`meet_ends`: the scaled
    expansion misses them by rounding), so a later warm start takes it as it is."""
    limits = _limits(problem.robot)
    ends_inverse = traj.kernel.ends_inverse
    best = (1.0, duration, traj, report)
    lo, hi, cut, checks = None, 1.0, False, 0  # lo: the largest factor that failed
    if is_past(deadline):
        return (*best, checks, True)
    if optimal_duration(traj.scaled(0.0), *limits) >= best[1] * (1.0 - options.min_gain):
        return (*best, checks, cut)
    while checks < options.candidates:
        if lo is None:
            factor = 1.0 - FIRST_STEP if hi == 1.0 else max(2.0 * hi - 1.0, 0.0)
        elif hi - lo <= RESOLUTION:
            break
        else:
            factor = 0.5 * (lo + hi)
        candidate = meet_ends(traj.scaled(factor), ends_inverse)
        duration = optimal_duration(candidate, *limits)
        if duration >= best[1] * (1.0 - options.min_gain):
            if factor == 0.0:
                break
            hi = factor  # no faster than the best: nearer the line may be
            continue
        verdict = _judged(problem, traj, candidate, checker, deadline, witnesses)
        if verdict is None:
            cut = True
            break
        checks += 1
        if verdict.ok:
            hi, best = factor, (factor, duration, candidate, verdict)
            if factor == 0.0:
                break
        else:
            lo = factor
    return (*best, checks, cut)


def _shrinks(problem, traj: KernelTrajectory, duration: float, report, options, checker,
             deadline):  # fmt: skip
    """The joint-wise shrink of traj, then the uniform one of its result: (joint factors,
    factor, proxy duration, trajectory, report, certificates spent, cut by the deadline)."""
    witnesses = []  # (time, pair) where candidates collided: `_judged`
    joint_factors, duration, traj, report, checks, cut = _joint_shrunk(
        problem, traj, duration, report, options, checker, deadline, witnesses
    )
    if cut:
        return joint_factors, 1.0, duration, traj, report, checks, cut
    factor, duration, traj, report, more, cut = _shrunk(
        problem, traj, duration, report, options, checker, deadline, witnesses
    )
    return joint_factors, factor, duration, traj, report, checks + more, cut


def _judged(problem, traj: KernelTrajectory, candidate, checker, deadline, witnesses: list):
    """The verdict on a candidate for traj's place; None where the deadline has passed
    before or during it. `witnesses`, (time, pair) where the shrinks' earlier candidates
    collided, are tested first (`CollisionChecker.verdict`), and a refusal adds its own:
    the same verdicts, a candidate running into a known obstacle refused sooner."""
    if is_past(deadline):
        return None
    verdict = checker.verdict(candidate, problem.ends(traj), deadline, witnesses=witnesses)
    if not verdict.ok and verdict.collision_pair is not None:
        witnesses.append((verdict.collision_time, verdict.collision_pair))
    return None if verdict.timed_out else verdict


def _joint_shrunk(
    problem,
    traj: KernelTrajectory,
    duration: float,
    report,
    options: RefineOptions,
    checker,
    deadline,
    witnesses: list,
):
    """The joint-wise shrink of traj, whose proxy duration is `duration` (see the module):
    f_d -> r_d f_d (`KernelTrajectory.joint_scaled`). Each round
    proposes for every joint its next factor (0, then bisecting toward the largest that
    failed, to RESOLUTION) and certifies the one the proxy finds fastest, if it beats the
    best so far by `min_gain`; at most `options.joint_candidates` certificates. The joint
    limits hold as for the uniform shrink: each coordinate is a convex combination of the
    plan's and the line's. (factors, proxy duration, trajectory, report, certificates
    spent, cut by the deadline); factors None and traj itself where none is certified."""
    best = (None, duration, traj, report)
    if is_past(deadline):
        return (*best, 0, True)
    if not options.joint_candidates or not traj.support_size:
        return (*best, 0, False)
    try:
        traj.joint_scaled(np.ones(traj.dim))
    except ValueError:  # a sum of kernels: no joint-wise coupling to scale
        return (*best, 0, False)
    grid = np.linspace(0.0, 1.0, PROXY_GRIDPOINTS + 1)
    line = traj.goal - traj.start
    F1, F2 = traj(grid, 1) - line, traj(grid, 2)
    limits = _limits(problem.robot)

    known = {}  # proxy durations by factors: a refused candidate leaves the others' as they were

    def proxy(r):
        key = r.tobytes()
        if key not in known:
            sd = path_velocities(line + F1 * r, F2 * r, grid, *limits)
            known[key] = float("inf") if sd is None else rest_to_rest_duration(grid, sd)
        return known[key]

    factors, failed = np.ones(traj.dim), np.full(traj.dim, -1.0)  # -1: none failed yet
    checks, cut = 0, False
    while checks < options.joint_candidates:
        proposals = []
        for d in range(traj.dim):
            if factors[d] == 0.0 or factors[d] - failed[d] <= RESOLUTION:
                continue
            r = factors.copy()
            r[d] = 0.0 if failed[d] < 0.0 else 0.5 * (failed[d] + factors[d])
            proposals.append((proxy(r), d, r))
        if not proposals:
            break
        found, d, r = min(proposals, key=lambda p: (p[0], p[1]))
        if found >= best[1] * (1.0 - options.min_gain):
            break
        candidate = meet_ends(traj.joint_scaled(r), traj.kernel.ends_inverse)
        verdict = _judged(problem, traj, candidate, checker, deadline, witnesses)
        if verdict is None:
            cut = True
            break
        checks += 1
        if verdict.ok:
            factors = r
            best = (tuple(float(x) for x in r), found, candidate, verdict)
        else:
            failed[d] = r[d]
    return (*best, checks, cut)


def shortcut_refit(
    problem, traj: KernelTrajectory, duration: float, options: RefineOptions, checker, deadline
):
    """The path shortcut, refitted and certified (see DETOUR), and its proxy duration, if
    TOPP-RA's velocity and acceleration optimum (`optimal_duration`: the velocity proxy
    misjudges a shortcut, which trades length for sharper bends) says it is faster than
    traj's `duration`; else None."""
    from .sampling import kernel_seed
    from .sphere_rrt import RELAXED_SHRINK, shortcut_path

    if not options.shortcut_iterations or not _detours(problem, traj, options, deadline):
        return None
    _, Q = traj.sample(64)
    try:
        short = shortcut_path(problem, Q, deadline=deadline)
        if is_past(deadline):
            return None
        seed = kernel_seed(problem, short, traj.kernel, REFIT_VIA)
    except PlanningInputError:
        return None
    return _optimized(problem, seed, True, options.shortcut_iterations, duration, options,
                      checker, deadline, grazes=RELAXED_SHRINK)  # fmt: skip


def _detours(problem, traj: KernelTrajectory, options: RefineOptions, deadline) -> bool:
    """Whether traj takes more than `options.detour` times the line's time at full speed
    (`velocity_duration`), on a problem with one goal and before the deadline."""
    if problem.goal_set or is_past(deadline):
        return False
    vlim = problem.robot.velocity_limit
    line = KernelTrajectory.straight(traj.start, traj.goal, traj.kernel)
    return velocity_duration(traj, vlim) > options.detour * velocity_duration(line, vlim)


def redrawn(
    problem,
    traj: KernelTrajectory,
    duration: float,
    options: RefineOptions,
    checker,
    deadline,
    draws=None,
):
    """Another way for a plan that detours even after its shortcut: `options.redraws` paths
    of the sphere sampler (relaxed spheres, RNG seeds REDRAW_SEED on,
    `options.redraw_samples` each: no mesh query), each refitted in the kernel; the one
    TOPP-RA's proxy finds fastest is optimized until certified (anchored,
    `shortcut_iterations`). (PlanResult, proxy duration) where that is faster than traj's
    `duration` by `min_gain`, else None; nothing is optimized where no refitted path itself
    promises that gain. A detour is mostly the way the sampler happened to find (its paths
    differ by 12% in length between draws), not a corner the shrinks or the shortcut can
    cut. `draws` (`redraws_of`) may have drawn them ahead."""
    from .sampling import kernel_seed
    from .sphere_rrt import RELAXED_SHRINK

    if not options.redraws or not options.shortcut_iterations:
        return None
    if not _detours(problem, traj, options, deadline):
        return None
    draws = draws or redraws_of(problem, options, deadline)
    best = None
    for k in range(options.redraws):
        drawn = draws[k]
        if is_past(deadline):
            return None
        if not drawn.found:
            continue
        try:
            seed = kernel_seed(problem, drawn.waypoints, traj.kernel, REFIT_VIA)
        except PlanningInputError:
            continue
        proxy = optimal_duration(seed, *_limits(problem.robot))
        if best is None or proxy < best[0]:
            best = (proxy, seed)
    if best is None or best[0] >= duration * (1.0 - options.min_gain):
        return None
    return _optimized(problem, best[1], True, options.shortcut_iterations, duration, options,
                      checker, deadline, grazes=RELAXED_SHRINK)  # fmt: skip


def redraws_of(problem, options: RefineOptions, deadline):
    """The new way's sphere-sampler draws (`redrawn`) of `problem`, not yet drawn: RNG seeds
    REDRAW_SEED on, the relaxed spheres, `options.redraw_samples` each."""
    from .sphere_rrt import RELAXED_SHRINK, SphereDraws

    attempts = [(REDRAW_SEED + k, RELAXED_SHRINK, options.redraw_samples)
                for k in range(options.redraws)]  # fmt: skip
    return SphereDraws(problem, attempts, deadline)


def repaired(
    problem, traj: KernelTrajectory, duration: float, options: RefineOptions, checker, deadline
):
    """traj's expansion shrunk by REFINE_REPAIR_SHRINK, past the obstacle that stopped the shrink,
    then optimized (not anchored: the norm term pulls toward the line) until certified,
    at most `options.repair_iterations` iterations; (PlanResult, proxy duration) if
    TOPP-RA finds it faster than traj's `duration` by `min_gain`, else None. Nothing is
    optimized where the shrunk candidate itself does not promise that gain."""
    if not options.repair_iterations or problem.goal_set or not traj.support_size:
        return None
    if is_past(deadline):
        return None
    seed = meet_ends(traj.scaled(REFINE_REPAIR_SHRINK), traj.kernel.ends_inverse)
    if optimal_duration(seed, *_limits(problem.robot)) >= duration * (1.0 - options.min_gain):
        return None
    return _optimized(problem, seed, False, options.repair_iterations, duration, options,
                      checker, deadline, cleared_only=True)  # fmt: skip


def _optimized(problem, seed, anchored: bool, iterations: int, duration: float, options,
               checker, deadline, cleared_only: bool = False, grazes: float = 0.0):  # fmt: skip
    """A run of the optimizer from `seed`, at most `iterations`, and its certificate:
    (PlanResult, proxy duration) where certified and faster than `duration` by the
    options' `min_gain`, else None. `cleared_only`: a run that has not passed the check on
    its way (its spheres still penetrate) is given up without a last check. `grazes` (m):
    how deep the seed's spheres may penetrate by design (`Planner.start`): the shortcut's
    and the new way's paths are drawn on the relaxed spheres. Side by side with none, all
    417 sample problems (scripts/compare_checkouts.py --every 1): every tuning-class plan
    the same; on the checking classes 10 motions changed, 1.17 s less motion in all for
    0.04 s more planning. Such a seed is first tried as it is, as the multi-start tries a
    last resort's path (`Planner.tried_as_is`): a path drawn on smaller spheres may
    already clear the meshes, where the run's steps, before its first check (the
    options' `slack_after`), push it off the shortest way. Side by side against its
    first check after `slack_after` steps, all 417 (--every 1): tuning classes 2.4 ms less
    mean planning for 0.3 ms longer mean motion, checking classes 3.2 ms less for 0.7 ms
    shorter (cage 1's shortcut, then, certified before a step, 12 steps sooner); 0.951 and 0.964
    of the time per problem at the median, 35 motions changed."""
    from .optimizer import Planner

    if is_past(deadline):
        return None
    try:
        planner = Planner(problem, None, checker)
        planner.deadline = deadline
        run = planner.start(seed, anchored=anchored, grazes=grazes)
        run = planner.advance(planner.tried_as_is(run) if grazes else run, iterations)
    except PlanningInputError:
        return None
    if cleared_only and run.status != "success":
        return None
    found = planner.finish(run)
    if not found.success:
        return None
    found_duration = optimal_duration(found.trajectory, *_limits(problem.robot))
    if found_duration >= duration * (1.0 - options.min_gain):
        return None
    return found, found_duration


def _limits(robot) -> tuple:
    """The robot's velocity and acceleration limits (None: a robot without, velocity only)."""
    return robot.velocity_limit, robot.acceleration_limit


def velocity_duration(
    trajectory: KernelTrajectory, velocity_limit, samples: int = PROXY_SAMPLES
) -> float:
    """The path's duration at full speed under the velocity limits alone (s): the sum over
    `samples` - 1 segments of max_j |dq_j| / v_j. A lower bound on any timing's duration
    and the measure of a detour (DETOUR), blind to a bend of a joint that is not the
    slowest (the refinement compares by `optimal_duration`)."""
    Q = trajectory(np.linspace(0.0, 1.0, samples))
    return float((np.abs(np.diff(Q, axis=0)) / np.asarray(velocity_limit)).max(axis=1).sum())


def optimal_duration(
    trajectory: KernelTrajectory, velocity_limit, acceleration_limit=None
) -> float:
    """TOPP-RA's time-optimal rest-to-rest duration (s) under velocity (and, if given,
    acceleration) limits on a PROXY_GRIDPOINTS grid (`timing.reachability`, with the
    kernel's exact derivatives); inf if there is no profile."""
    if np.abs(trajectory.goal - trajectory.start).max() < 1e-9 and not trajectory.support_size:
        return 0.0
    grid = np.linspace(0.0, 1.0, PROXY_GRIDPOINTS + 1)
    sd = path_velocities(
        trajectory(grid, 1), trajectory(grid, 2), grid, velocity_limit, acceleration_limit
    )
    return float("inf") if sd is None else rest_to_rest_duration(grid, sd)


@one_blas_thread
def shorten(
    problem,
    result: PlanResult,
    options: RefineOptions | None = None,
    checker=None,
    deadline: float | None = None,
) -> PlanResult:
    """The plan with its deformation shrunk as far as the certificate allows (see the
    module); `result` itself if it failed, is not a KernelTrajectory, or nothing shorter is
    certified. The refinement's wall time is added to `planning_time` and kept in
    `timings["refine"]`; `result.refinement` (a Refinement) says what it did."""
    from .validation import CollisionChecker

    options = options or RefineOptions()
    traj = result.trajectory
    if not result.success or not isinstance(traj, KernelTrajectory) or not traj.support_size:
        return result
    t0 = time.perf_counter()
    checker = checker or CollisionChecker(problem.robot, problem.scene)
    robot = problem.robot
    original, original_report = traj, result.validation
    before = optimal_duration(original, *_limits(robot))
    refined, duration, report = traj, before, result.validation
    taken = set()  # the other ways kept: the refitted shortcut, then a new path
    if options.shortcut_iterations and _detours(problem, traj, options, deadline):
        draws = redraws_of(problem, options, deadline)
        draws.start()  # the new way's draws, on the other core while the shortcut runs
        try:
            for name, way in (("shortcut", shortcut_refit),
                              ("redrawn", functools.partial(redrawn, draws=draws))):  # fmt: skip
                found = way(problem, refined, duration, options, checker, deadline)
                if found is not None:
                    taken.add(name)
                    refined, duration = found[0].trajectory, found[1]
                    report = found[0].validation
        finally:
            draws.close()
    joint_factors, factor, duration, refined, report, checks, cut = _shrinks(
        problem, refined, duration, report, options, checker, deadline
    )
    repair = None if cut else repaired(problem, refined, duration, options, checker, deadline)
    if repair is not None:
        found, duration = repair
        refined, report = found.trajectory, found.validation
    spent = time.perf_counter() - t0
    out = dataclasses.replace(
        result, trajectory=refined, validation=report, timings=dict(result.timings)
    )
    if refined is not original:
        refined.freeze()
    out.timings["refine"] = spent
    out.planning_time = result.planning_time + spent
    out.refinement = Refinement(
        factor, before, duration, checks, cut, original, original_report,
        "shortcut" in taken, repair is not None, joint_factors, "redrawn" in taken,
    )  # fmt: skip
    return out
