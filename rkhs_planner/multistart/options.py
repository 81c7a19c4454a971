"""The multi-start's settings: how many seeds, how they are drawn, how iterations are
shared among them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PlanningInputError, check_field_types


@dataclass(frozen=True)
class MultiStartOptions:
    """How many seeds, how they are drawn, and how the iterations are shared among them.

    Provenance: every value below was set on the five tuning classes (bookshelf_small,
    bookshelf_tall, box, table_pick, table_under_pick; their problems 1-20 at first, then
    1-60) by `scripts/bench_mbm.py`; cage and bookshelf_thin were never tuned on and serve
    as the check (`docs/mbm/summary.md` reports both groups apart). None was chosen for a
    single problem: each trades the cost of a plan that succeeds early against the success
    of the hard ones, as its comment says.
    """

    # random seeds through independent via-configurations: more find more homotopies,
    # each costs one scoring sample set and, if tried, a quantum of iterations
    n_seeds: int = 16
    # normalized times of the via points: more give seeds with more bends, each a point to
    # draw
    via_times: tuple[float, ...] = (0.25, 0.5, 0.75)
    # rad: standard deviation of the via points about the line; larger reaches farther
    # homotopies, more seeds start in collision
    spread: float = 0.7
    # seeds bending the whole line one way, shortest first: the usual winners; more cost
    # scoring like n_seeds
    n_bends: int = 32
    # rad: bend sizes, split evenly among the bends; larger bends round bigger obstacles
    # but lengthen the path
    bend_spreads: tuple[float, ...] = (0.2, 0.35, 0.5, 0.7)
    # seed order: score (m of summed hinge cost) + this * relative excess length; 16 ranks
    # a seed 6% longer as one penetrating about 1 m-sample more (short paths stay short)
    length_weight: float = 16.0
    quantum: int = 15  # iterations a seed gets in the first round: a seed that clears at
    # all cleared within about 10 on the tuning classes; more wastes time on stuck ones.
    # The last resorts get the same before the next is drawn. 30 and 45 for them alone,
    # side by side on the 134 sample problems that reach the last resorts
    # (scripts/compare_checkouts.py --records docs/mbm/records.csv --min-seeds 5): tuning
    # -8.5 and +3.0 ms mean planning (noise) for 0.3 ms shorter motion; checking -3.3 and
    # -4.4 ms for 45.8 and 20.9 ms longer motion (cage keeps a relaxed path that detours
    # where a fresh draw finds a shorter one): 15 stays
    # own runs carried into later rounds, lowest obstacle cost first (beside every run of a
    # path drawn on smaller spheres, `Schedule.later_rounds`): more hedge against a
    # misleading cost, each gets fewer of the later iterations
    keep: int = 4
    run_iterations: int = 120  # most iterations of one run: past ~100 none cleared
    # iterations of all runs together: the search's budget (deterministic, unlike a clock;
    # about 2 s of iterations at ~0.8 ms each, the old time budget)
    iteration_budget: int = 2400
    # of the budget, for first rounds of new seeds: more tries more seeds, leaves fewer
    # iterations to finish the best runs
    explore_share: float = 0.5
    # times at which a seed's cost is scored (of [0, 1]): more orders the seeds more
    # truly, costs more per scored seed
    score_samples: int = 24
    # seeds scored at a time, as the order needs them: larger batches cost less per seed
    # but score seeds that may never run. A cost only: the order is the same at any batch
    # (`seed_order`). Side by side on every 3rd sample problem, chosen on the tuning
    # classes: 4 took 0.936 of 12's time per problem at the median (checking classes
    # 0.931), 1 took 1.050 of 4's (1.054); every plan the same
    score_batch: int = 4
    # seeds tried before the last resorts: the own seeds' wins fall off after about 4.
    # Swept side by side (scripts/compare_checkouts.py, full records, the sample problems
    # a sweep showed needing 3 seeds or more; 5 seeds or more for 5), per problem reached:
    # 2 gave on the tuning classes 6.6 ms less planning for 4.8 ms more motion (a wash by
    # the refinement's rule, a millisecond of planning for one of motion), on the checking
    # classes 7.1 ms more for 93 ms more motion (cage's own seeds 3 and 4 find short ways
    # where the sphere paths detour); 3 gave tuning 0.0 ms for 0.7 ms more motion,
    # checking 5.2 ms more for 10.8 ms more; 5 gave tuning 3.9 ms more for 2.7 ms less,
    # checking 8.7 ms more for 2.2 ms less: 4 stays
    last_resort_after: int = 4
    # ... or none if even the best seed's key is above this (m-samples of hinge cost: every
    # seed starts deep in collision, as under a table top), and the bold runs go first.
    # Swept again once the bold runs came after the last resorts elsewhere, side by side on
    # the 199 sample problems that needed a second seed (scripts/compare_checkouts.py, full
    # records): 2.5 took 1.026 (tuning) and 1.033 (checking) of 5's time per problem at the
    # median, tuning 0.33 s more planning in all for 0.24 s less motion, checking 1.13 s more
    # for 2.73 s more motion (cage's bold escapes are long); 10 took 1.009 and 1.004,
    # tuning 0.20 s more for 0.78 s more motion (table_under_pick's), checking the same:
    # 5 stays
    hopeless_key: float = 5.0
    # lambdas of bold straight-line runs (the default is 8): which escapes from under a
    # table varies by problem, so four are tried, the one that escaped most often first.
    # They go first only where every seed starts deep in collision (`hopeless_key`), else
    # after the last resorts before the later rounds. Side by side (scripts/
    # compare_checkouts.py, every sample problem that needed a second seed, full records),
    # against right after the line as before: tuning classes 130/130 both, 17.1 -> 15.7 s
    # of planning in all, 0.983 of the time per problem at the median, mean motion 3.3 ms
    # shorter; checking classes 69/69, 12.5 -> 11.3 s, 0.969, motion +0.1 ms. Never first
    # (not even in the hopeless case): tuning 18.5 -> 15.4 s but table_under_pick's mean
    # motion 54 ms longer (its sphere paths, not the bold escapes, won)
    bold_steps: tuple[float, ...] = (1.0, 0.6, 0.8, 1.25)
    # iterations each bold run gets (the one of lowest obstacle cost then gets as many
    # again): more lets a slow escape finish, delays what comes after them
    bold_quantum: int = 12
    # iterations after which a run in its first quantum must have brought its obstacle
    # cost to at most `stall_ratio` of its seed's, else it yields the rest of the quantum
    # (it stays alive for the later rounds). Runs that clear mostly halve their cost within
    # a few iterations; stuck ones hover. Set on the tuning classes' first-round runs
    # (every 2nd problem, one process): 2 of their 126 first-round winners would have
    # yielded, and 23% of the first-round iterations were saved; on the checking classes
    # (cage, bookshelf_thin) 2 of 41 and 22%. 0 turns it off.
    stall_after: int = 6
    stall_ratio: float = 0.6  # of the seed's obstacle cost, see stall_after
    # True: once the first own seed has failed, the extra seeds start their long work
    # ahead in background threads (`last_resorts.LastResorts.prepare`: the sphere
    # sampler's draws, the same paths, on the other core). Off by default: side by side on
    # the 137 sample problems that reach the last resorts, one process, two threads
    # (SPHERE_DRAW_THREADS), the 73 won by a sphere path took 0.918 of the time per problem
    # at the median, but the 64 won otherwise 1.161 (the draws they never use slow the
    # optimizer's core by about a quarter, more than a compute-only thread does); sums
    # 50.4 -> 44.3 s, p95 1.28 -> 1.08 s, every plan the same. One thread: 0.943 and 1.069.
    # Again with the sampler twice as fast (stop 30), on the 139 problems that reach the last
    # resorts: 1.095 (tuning) and 1.070 (checking) of the time per problem at the median,
    # sums 12.5 -> 12.9 s and 10.4 -> 10.2 s, every plan the same: still off.
    background_draws: bool = False
    rng_seed: int = 0  # of the random seeds: not tuned, the search is deterministic given it

    def __post_init__(self):
        check_field_types(self)
        checks = {
            "rng_seed": self.rng_seed >= 0,
            "n_seeds": self.n_seeds >= 0,
            "spread": self.spread >= 0,
            "quantum": self.quantum >= 1,
            "n_bends": self.n_bends >= 0,
            "bend_spreads": len(self.bend_spreads) >= 1 and min(self.bend_spreads) >= 0,
            "length_weight": self.length_weight >= 0,
            "score_batch": self.score_batch >= 1,
            "keep": self.keep >= 1,
            "run_iterations": self.run_iterations >= self.quantum,
            "iteration_budget": self.iteration_budget >= self.quantum,
            "explore_share": 0 < self.explore_share <= 1,
            "score_samples": self.score_samples >= 2,
            "last_resort_after": self.last_resort_after >= 0,
            "hopeless_key": self.hopeless_key >= 0,
            "bold_steps": all(np.isfinite(b) and b > 0 for b in self.bold_steps),
            "bold_quantum": self.bold_quantum >= 1,
            "stall_after": self.stall_after >= 0,
            "stall_ratio": 0.0 <= self.stall_ratio <= 1.0,
            "via_times": all(0 < t < 1 for t in self.via_times),
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            values = ", ".join(f"{k}={getattr(self, k)!r}" for k in bad)
            raise PlanningInputError(f"impossible multi-start settings: {values}")
