"""The multi-start's schedule: which run gets the next iterations, until one passes the
dense check and its certificate.

A low-dimensional trajectory space makes diverse seeds cheap (the paper's discussion):
a seed is the minimum-RKHS-norm trajectory through a few random via-configurations, or
the straight line optimized with a bolder step. Seeds are scored on a coarse grid
by the workspace cost, weighted by their excess length, and optimized from the most
promising on; paths found otherwise (an approach through a backed-off goal, CHOMP's,
RRT-Connect's) are the last resorts. The first run that passes the dense check is
returned.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator
from functools import cached_property

import numpy as np

from ..collision import CollisionModel
from ..optimizer import Planner, PlannerOptions, Run, deadline_after
from ..problem import Problem
from ..result import PlanResult
from ..threads import one_blas_thread
from ..trajectory import KernelTrajectory
from .options import MultiStartOptions
from .seeds import SeedFamily, clear_line_key, random_seeds, seed_order

WARM_START = "warm start"  # the seed kind of a previous plan tried first
# yielded by extra seeds: the later rounds come here, the extra seeds after it only if
# they fail (`Schedule.last_resort`)
LATER_ROUNDS = ("later rounds", None)

# extra_seeds(planner): (kind, trajectory) pairs, or (kind, trajectory, grazes) with how
# deep (m) the seed's spheres may penetrate by design (`Planner.start`), drawn lazily
# (`last_resort_seeds`). An
# iterable with a `prepare()` method is told when the first own seed has failed (it may
# start long work ahead, in the background: MultiStartOptions.background_draws); one with
# `close()` is closed when the plan ends.
ExtraSeeds = Callable[[Planner], Iterable[tuple]]


def is_previous_plan(result: PlanResult) -> bool:
    """Whether `result` is a warm start that passed the dense check before any update: the
    previous plan itself, unchanged (the scene changed nowhere near it)."""
    return result.seed_kind == WARM_START and result.nit == 0


class Schedule:
    """The state of one multi-start search on `planner`: the seeds in their order, the runs
    started from them, the iterations spent, and the last resorts drawn so far.

    Each `attempt` gives a run more iterations and counts them; the phases (`warm_start`,
    `first_round`, `last_resort`, `later_rounds`) each return whether a run succeeded."""

    def __init__(
        self, planner: Planner, options: MultiStartOptions, extra_seeds: ExtraSeeds | None
    ):
        self.planner, self.options = planner, options
        self.tried: list[tuple[str, Run]] = []  # (label, run) in the order first tried
        self.used = 0  # iterations of all runs
        self.line = planner.straight()
        self.runs: dict[int, Run] = {}  # by index into `seeds`, once started
        self._extra_seeds = extra_seeds
        self._last_resorts: Iterator[tuple] | None = None
        self._paused = False  # drawn up to LATER_ROUNDS: the rest wait for `final`

    @cached_property
    def own(self) -> SeedFamily:
        """The line and the random via-point seeds (`random_seeds`), made on first use: a
        warm start that passes, or a clear line that passes in its first quantum, needs
        none of them."""
        own = random_seeds(self.planner, self.options).led(self.line)
        assert len(own) == self.n_own
        return own

    @property
    def n_own(self) -> int:
        """How many own seeds there are (the line and the via-point seeds), known before
        they are made."""
        return 1 + self.options.n_seeds + self.options.n_bends

    @property
    def bolds(self) -> range:
        """The bold runs' indices, after the own seeds'."""
        return range(self.n_own, self.n_own + len(self.options.bold_steps))

    def seed(self, k: int) -> tuple[str, KernelTrajectory, float | None]:
        """(label, seed, step) of index k: the line (0), a via-point seed, or a bold run of
        the line; only a via-point seed needs the own seeds made."""
        if k == 0:
            return "straight", self.line, None
        if k in self.bolds:
            step = self.options.bold_steps[k - self.n_own]
            return f"straight (step {step:g})", self.line, step
        return f"via-points #{k - 1}", self.own[k], None

    def attempt(self, label: str, run: Run, iterations: int) -> bool:
        """Advance `run` by up to `iterations` (within its `run_iterations`); True if it
        succeeded."""
        if not any(r is run for _, r in self.tried):
            self.tried.append((label, run))
        before = run.nit
        self.planner.advance(run, min(iterations, self.options.run_iterations - run.nit))
        self.used += run.nit - before
        return run.status == "success"

    def spent(self, share: float = 1.0) -> bool:
        """Whether more than `share` of the iteration budget is used, or the time is up."""
        return self.used > share * self.options.iteration_budget or self.planner.late()

    def attempt_seed(self, k: int, iterations: int) -> bool:
        """`attempt` on the run of seed k, started on first use. A new run that has not
        brought its obstacle cost down by its `stall_after`-th iteration (`stalled`) yields
        the rest of `iterations`; it stays alive for the later rounds."""
        label, seed, step = self.seed(k)
        if k not in self.runs:
            self.runs[k] = self.planner.start(None if seed is self.line else seed, step=step)
        run, first = self.runs[k], self.options.stall_after
        if run.nit or not 0 < first < iterations:
            return self.attempt(label, run, iterations)
        if self.attempt(label, run, first) or run.status != "running" or self.stalled(run):
            return run.status == "success"
        return self.attempt(label, run, iterations - first)

    def stalled(self, run: Run) -> bool:
        """Whether no evaluation of `run` so far has brought the obstacle cost to
        `stall_ratio` of its seed's (a seed of zero cost never stalls)."""
        costs = run.history["obstacle"]
        return bool(costs) and costs[0] > 0 and min(costs) > self.options.stall_ratio * costs[0]

    def last_resort(self, final: bool = False) -> bool:
        """Try the extra seeds, made lazily: each only if the one before failed, a quantum
        each, up to LATER_ROUNDS. `final` (after the later rounds): the seeds after it,
        each run to its `run_iterations`, as nothing else is left to share them with."""
        if self._extra_seeds is None or self._paused != final:
            return False
        ms = self.options
        for kind, traj, *grazes in self.extra():
            if traj is None:  # LATER_ROUNDS
                self._paused = True
                return False
            if self.planner.late():  # a seed made past the deadline is not started
                break
            run = self.planner.start(traj, anchored=True, grazes=grazes[0] if grazes else 0.0)
            run = self.planner.tried_as_is(run)
            if self.attempt(kind, run, ms.run_iterations if final else ms.quantum):
                return True
            if self.planner.late():
                break
        return False

    def extra(self) -> Iterator[tuple]:
        """The extra seeds' iterator, made on first use (making it computes nothing)."""
        if self._last_resorts is None:
            self._last_resorts = iter(self._extra_seeds(self.planner))
        return self._last_resorts

    def prepare(self) -> None:
        """Tell the extra seeds that they will likely be needed (see ExtraSeeds)."""
        if self._extra_seeds is not None and self.options.background_draws:
            prepare = getattr(self.extra(), "prepare", None)
            if prepare is not None:
                prepare()

    def close(self) -> None:
        """Close the extra seeds' iterator, if made (their background work stops)."""
        close = getattr(self._last_resorts, "close", None)
        if close is not None:
            close()

    def order(self) -> Iterator[tuple[int, float]]:
        """`seed_order` of the own seeds. A line that its score grid finds clear leads that
        order whatever the other seeds score (`clear_line_key`), so it comes first before
        they are made."""
        lead = clear_line_key(self.planner, self.line, self.options)
        if lead is not None:
            yield 0, lead
        for k, key in seed_order(self.planner, self.own, self.options):
            if lead is not None and k == 0:
                continue
            yield k, key

    def warm_start(self, traj: KernelTrajectory, certified_in: CollisionModel | None) -> bool:
        """A previous plan, anchored. The meshes judge it before its first step (a certified
        plan whose spheres may graze), unless the scene came nearer to it than in
        `certified_in` (the model it was certified in; None: unknown) and its spheres now
        penetrate deeper than the options' `validate_slack`: that check would fail, and
        its witnesses would only slow the repair."""
        planner = self.planner
        run = planner.start(traj, anchored=True)
        closer = certified_in is None or planner.scene_came_closer(run.traj, certified_in)
        run.judge_seed_above = -planner.options.validate_slack if closer else -np.inf
        return self.attempt(WARM_START, run, 2 * self.options.quantum)

    def first_round(self) -> bool:
        """A quantum for each seed in `order` while the exploration share lasts, with the
        last resorts (and, where every seed starts deep in collision, the bold runs first)
        where `plan_multistart` says."""
        ms, planner = self.options, self.planner
        done = False
        for n, (k, key) in enumerate(self.order()):
            if n == 0 and key > ms.hopeless_key:  # every seed starts deep in collision
                done = self.hopeless()
            elif n == ms.last_resort_after:
                done = self.last_resort()
            if done or planner.late() or (n and self.spent(ms.explore_share)):
                break
            if n == 1:
                self.prepare()
            done = self.attempt_seed(k, ms.quantum)
            if done:
                break
        return done

    def hopeless(self) -> bool:
        """Every seed starts deep in collision: the bold runs first, then the last
        resorts."""
        self.prepare()
        return self.bold_runs() or self.last_resort()

    def bold_runs(self) -> bool:
        """The bold runs of the line not yet started, `bold_quantum` iterations each; the
        one of lowest obstacle cost then gets a second quantum."""
        ms, runs = self.options, self.runs
        fresh = [b for b in self.bolds if b not in runs]
        for b in fresh:
            if self.spent() or self.planner.late():
                return False
            if self.attempt_seed(b, ms.bold_quantum):
                return True
        going = [b for b in fresh if runs[b].status == "running"]
        if going and not self.spent() and not self.planner.late():
            return self.attempt_seed(min(going, key=lambda b: runs[b].obstacle), ms.bold_quantum)
        return False

    def later_rounds(self) -> bool:
        """The live runs of paths drawn on smaller spheres, and the `keep` other live runs
        of lowest obstacle cost, their iterations doubled each round, until the budget is
        spent. A drawn path grazes the covering spheres by design (`Run.grazes`), so its
        obstacle cost stays up where its way is clear of the meshes, while an own seed
        stuck in a local minimum may cost less: ranked together, the drawn ways were
        dropped a few iterations short of their certificate."""
        ms = self.options
        done = False
        quantum = 2 * ms.quantum
        while not done and not self.spent():
            alive = [
                r for _, r in self.tried if r.status == "running" and r.nit < ms.run_iterations
            ]
            if not alive:
                break
            drawn = [r for r in alive if r.grazes > 0.0]
            others = sorted((r for r in alive if r.grazes == 0.0), key=lambda r: r.obstacle)
            for run in drawn + others[: ms.keep]:
                if self.attempt("", run, quantum) or self.spent():
                    done = run.status == "success"
                    break
            quantum *= 2
        return done

    def chosen(self, done: bool) -> tuple[str, Run]:
        """(label, run) to report: the success, else the live run of lowest cost, else (the
        time limit came before the first run) the line, not stepped."""
        if done:
            return next((lab, r) for lab, r in self.tried if r.status == "success")
        if self.tried:
            return min(self.tried, key=lambda x: (x[1].status != "running", x[1].obstacle))
        return "straight", self.planner.start()


@one_blas_thread
def plan_multistart(
    problem: Problem,
    options: PlannerOptions | None = None,
    multistart: MultiStartOptions | None = None,
    extra_seeds: ExtraSeeds | None = None,
    time_limit: float | None = None,
    warm_start: PlanResult | KernelTrajectory | None = None,
) -> PlanResult:
    """Share iterations among many seeds, first come first served, until one passes the
    dense check and its certificate.

    `warm_start`, a previous plan (the same start and goal, the scene changed since: its
    PlanResult, or its trajectory alone), is tried first, anchored: its kernel expansion
    is the seed, and the norm term pulls towards it, not back to the line. Where nothing
    came nearer it passes as it is (`is_previous_plan`); the own seeds are made only if it
    fails. A PlanResult tells which scene it was certified in, so a check that the moved
    objects would fail is skipped (`Schedule.warm_start`); a bare trajectory is checked
    first.

    First round: the straight line and the random via-point seeds in `seed_order` (least
    penetrating first, length-weighted), `quantum` iterations each while `explore_share`
    of the iteration budget lasts. `extra_seeds(planner)`, (kind, trajectory[, grazes])
    tuples of paths found otherwise (`last_resort_seeds`), each anchored and first tried
    as it is (where its spheres penetrate less than `validate_slack`, plus `grazes` where
    the path was drawn on smaller spheres: a sphere path grazes the meshes by design, and
    may already be clear of them; only a pass counts, `Run.seed_failure_counts`), come
    after the first `last_resort_after` seeds, up to
    where they yield LATER_ROUNDS: those after it (a sampler that checks exact meshes
    state by state, seconds where the rest take milliseconds) wait for the later rounds.

    Then come *bold* runs of the line, `bold_quantum` iterations each with the larger
    steps 1/lambda of `bold_steps`, the one of lowest obstacle cost then a second
    quantum: an arm that starts deep under a table top gets out in a few large steps
    where the default step, tuned for shallow contacts, stalls; which step escapes
    varies from problem to problem, so several are tried. Where even the best seed's key
    exceeds `hopeless_key` (every seed starts deep in collision) they go first of all,
    before the extra seeds. Elsewhere they come after the extra seeds: a shallow contact
    is escaped by the via-point seeds or a last resort as well, and sooner
    (`MultiStartOptions.bold_steps` has the figures).

    A seed that clears at all clears within a few iterations; one that does not is usually
    stuck in a local minimum, so later rounds continue only the `keep` runs of lowest
    obstacle cost, and every run of a path drawn on smaller spheres (whose cost stays up by
    design), doubling their iterations each round, until `iteration_budget` iterations
    (all runs together) are spent. Then come the extra seeds after LATER_ROUNDS.

    Budgets of iterations and seeds decide the search, so it is deterministic for a given
    `multistart.rng_seed`. `time_limit` (s; and the problem's own, the request's
    `allowed_planning_time`, whichever is shorter) may only cut it short, between
    iterations or inside a check: the result then has status "time_limit". On failure the
    result is the lowest-cost run's. `result.phases` holds the wall time of each phase that
    ran (the first round's includes the last resorts it reaches).
    """
    ms = multistart or MultiStartOptions()
    t0 = time.perf_counter()
    deadline = deadline_after(t0, time_limit, problem.time_limit)
    planner = Planner(problem, options)
    planner.deadline = deadline
    schedule = Schedule(planner, ms, extra_seeds)
    phases = {
        "warm start": lambda: (
            warm_start is not None and schedule.warm_start(*_previous(warm_start))
        ),
        "first round": schedule.first_round,
        "last resorts": lambda: not planner.late() and schedule.last_resort(),
        "bold runs": schedule.bold_runs,
        "later rounds": schedule.later_rounds,
        "final last resorts": lambda: not planner.late() and schedule.last_resort(final=True),
    }
    spent: dict[str, float] = {}
    done = False
    try:
        for name, phase in phases.items():
            if done:
                break
            begun = time.perf_counter()
            done = phase()
            spent[name] = time.perf_counter() - begun
    finally:
        schedule.close()
    label, run = schedule.chosen(done)
    result = planner.finish(run)
    tried = len(schedule.tried)
    result.seeds_tried, result.seed_kind = tried, label
    result.total_iterations = schedule.used
    if not result.success:
        if planner.late():
            result.status = "time_limit"
            result.message = (
                f"time limit of {deadline - t0:g} s reached ({tried} seeds tried); "
                f"best: {result.message}"
            )
        else:
            result.message = (
                f"no seed passed the dense check ({tried} tried); best: {result.message}"
            )
    result.timings["setup"] = planner.setup_time
    result.phases = spent
    result.planning_time = time.perf_counter() - t0
    return result


def _previous(
    warm: PlanResult | KernelTrajectory,
) -> tuple[KernelTrajectory, CollisionModel | None]:
    """A warm start's trajectory, and the model it was certified in where known."""
    report = getattr(warm, "validation", None)
    return getattr(warm, "trajectory", warm), getattr(report, "checked_by", None)
