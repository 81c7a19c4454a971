"""Every tuned module-level constant of the package, in one place, by stage.

A setting is a number somebody chose that trades something: a resolution, a tolerance, a
margin, a budget, a sample count. Each comes with its units, what a larger (or smaller)
value trades, and where it was measured or why it has this value; "not measured" says that
nothing records how it was chosen. The modules import them from here (some under a
shorter local name, e.g. `refine.FIRST_STEP` is SHRINK_FIRST_STEP), so the value documented
here is the value in force.

The per-call settings are the option dataclasses, which keep their own field comments:
`optimizer.PlannerOptions` (kernel, step, cost, sampling, validation schedule),
`multistart.MultiStartOptions` (seeds and the iteration budget) and `refine.RefineOptions`
(the refinement's certificates and levers; its defaults `detour` and
`shortcut_iterations` are DETOUR and SHORTCUT_ITERATIONS below).

Not settings, and left where they are: definitions and facts (joint and frame names, paths,
file formats, the Panda's datasheet limits and its 1 kHz control rate `timing.DEFAULT_DT`,
the quintic splines and jerk order of the timing, the grasp yaws, option tuples such as
`KERNELS`), the paper's planar test robots (`planar`) and experiment protocols
(`experiments`), and presentation: colours, camera and trace drawing (`visualize`,
`plots`), progress lines (`cli`, `progress`) and the benchmark's own classes and overrun
target (`benchmark`).

"The sample" is the MotionBenchMaker sample (`scenes/mbm_panda`, `scripts/bench_mbm.py`,
results in `docs/mbm/`); "the tuning classes" are its bookshelf_small, bookshelf_tall, box,
table_pick and table_under_pick.
"""

# --- the process --------------------------------------------------------------------------

# bytes: blocks below this come from glibc's heap, not fresh pages (`memory`); glibc's own
# ceiling for its sliding threshold on 64-bit systems. Plans measured 14% faster at the
# median with this and MALLOC_TRIM_THRESHOLD (12 sample problems, both settings alternated
# in one process).
MALLOC_MMAP_THRESHOLD = 32 * 1024 * 1024
# bytes: freed heap memory the process keeps before giving it back. More keeps more memory
# for reuse; a plan's arrays peak at a few tens of megabytes.
MALLOC_TRIM_THRESHOLD = 256 * 1024 * 1024

# --- problem: reading the inputs ----------------------------------------------------------

# bytes: larger YAML input files are refused. Larger admits bigger files at the memory of
# parsing them. Not measured: a scene of 3000 objects is about 1 MB, so this stops only
# runaway inputs.
MAX_FILE_BYTES = 64 * 2**20

# --- cost: the witness terms from the mesh check (the rest is PlannerOptions) -------------

# m: hinge width of witness terms. Larger pushes a witnessed pair farther apart than the
# check needs, smaller lets it graze again. Set on the counter-top problems
# (scripts/bench_countertop.py) when witness terms came in.
WITNESS_MARGIN = 0.005
# m: a witness counts as clear past this hull distance, and the mesh check runs again only
# when all are. Larger checks again later, smaller may check while still grazing. Set with
# WITNESS_MARGIN.
WITNESS_CLEAR = 0.001
# count: colliding runs the mesh check reports per validation. Larger gives more witnesses
# per check, each a distance query per iteration from then on. Set with WITNESS_MARGIN.
WITNESS_RUNS = 8

# --- optimizer ------------------------------------------------------------------------------

# ratio: an anchored run (a path found otherwise, refitted: its seed is its prior) divides
# its obstacle step by a divisor that doubles after a step that raised the obstacle cost
# and halves back toward 1 after one that lowered it, up to this (`Planner._update`; 1
# turns it off). The max reduce steps only at the sections' worst points, and in a tight
# passage a relaxed sphere path's run swung between two sets of them for its whole quantum
# (cage 51: costs 0.088, 0.135, 0.077, 0.156, ...; damped, its first relaxed path is
# certified, 0.32 -> 0.13 s). Side by side on all 417 sample problems
# (scripts/compare_checkouts.py --every 1; times corrected by the ratio of the unchanged
# plans, the run's control): at 8, on the tuning classes 19 plans changed, 3.21 -> 3.12 s
# of planning, 0.04 s less motion in all; checking classes 21, 4.35 -> 4.18 s, 0.91 s
# less. At 2, tuning 17 changed, 0.02 s more planning, 0.19 s more motion; checking 0.07 s
# less, 0.86 s less. Own seeds damped too (at 8): tuning classes 1.1 ms less mean
# planning (uncorrected) for 5.6 ms more mean motion, a loss by the refinement's rule:
# they stay undamped.
ANCHORED_DAMPING_MAX = 8.0
# decimals of m (10 um): witness distances, points and normals are rounded to this. coal's
# GJK/EPA answers vary by ~1e-11 with the queries made before in the process (CHOMP
# amplified it); more decimals would let a plan depend on what was planned before it.
WITNESS_DECIMALS = 5

# --- optimizer: kernels, trajectories, constraints, goal sets -----------------------------

# count: kernel products (rows x support) from which the Gaussian applies (and a kernel
# trajectory evaluates) through numpy's vectorized exp and a matrix product instead of its
# compiled loop. Speed only (the two agree to rounding): a compiled call costs about 1 us,
# numpy's several; on this machine the two cost the same at about 1000 products (40 x 50:
# compiled 50 us, numpy 34; 24 x 20: 15 against 22; 400 x 100: 1060 against 300).
VECTOR_APPLY = 1024
# normalized time: support times closer than this merge into one support point. Larger
# merges nearly coincident terms. Not measured: a floating-point tolerance far below any
# sample spacing.
SUPPORT_MERGE_TOL = 1e-12
# count: samples of [0, 1] on which the joint limits are held. Larger catches shorter
# excursions past a limit, costs a larger evaluation per step. Not swept: raised from 200
# with the limit ramp, for table_under_pick whose starts lie on a limit.
LIMIT_CHECK_SAMPLES = 400
# count: blocks of that grid whose limits are first bounded without evaluating the
# trajectory (`LimitTargets.may_violate`); only the unsure blocks are evaluated. Speed only:
# a block the bound calls inside is inside. Not swept.
LIMIT_BLOCKS = 32
# rad: least tolerance past a joint-limit target. Larger ends the corrections sooner,
# nearer the limit. Chosen below the dense check's CHECK_LIMIT_TOL (1e-9).
LIMIT_TARGET_TOL = 1e-10
# normalized time over which a start or goal on its limit moves off it to the full limit
# margin. Shorter leaves the limit more steeply. Not swept: introduced with
# LIMIT_CHECK_SAMPLES.
LIMIT_RAMP = 0.05
# count: active-set rounds of `constrain`, at most (then the dense check judges). Larger
# meets more limit targets, at one more projection per round. Not measured.
LIMIT_ROUNDS = 8
# ratio: a constraints' Gram matrix (`kernels.matrix.solve_gram`) is solved by Cholesky when
# its pivots' squared ratio, an estimate of its condition number, is below this; else by
# least squares, whose SVD gives the minimum-norm answer where constraints nearly coincide.
# Cholesky's error grows with the condition number times the rounding (1e-16): here it
# stays near 1e-12 of the answer even if the estimate is a hundredth of the true number.
# The solve is 11 times faster for 35 constraints. Not tuned. The solves of 25 plans of
# table_under_pick and bookshelf_tall (tuning classes, the limit projections of their
# bold runs): 349, condition numbers of median 5.6, 92% below 1e6, the largest 7e11; 314
# pass the pivots' test. Of 25 plans of cage and bookshelf_thin (checking classes): 26,
# nearly all the via-point seeds' (2.8), all passing.
GRAM_PIVOT_RATIO = 1e4
# rad: the most one goal-set step moves the end. Larger slides off a colliding goal in
# fewer iterations but may step past where damped least squares re-meets the pose. The
# pose solver's own step cap (REPAIR_STEP), not swept; introduced with the goal sets
# (`scripts/bench_mbm.py --goal-sets`, docs/mbm/goal_sets.md).
GOAL_STEP = 0.05

# --- multi-start and last resorts ---------------------------------------------------------

# rad: via points are clipped this far inside the joint limits, so a seed does not start on
# a limit `constrain` must first push it off. Larger narrows the seeds' range. Not swept
# (the multi-start's first value).
VIA_INSIDE = 0.02
# s: RRT-Connect's time limit when it plans alone (the benchmark's rrtconnect planner).
RRT_TIME = 10.0
# state checks: OMPL's RRT-Connect's budget as the last resort, counted, not timed, so a
# seeded plan is the same under any load. About RRT_TIME on this machine on a slow day
# (29-43 thousand exact mesh state checks per second on four hard sample problems; on a
# fast day five times as many). Less gives up sooner on the problems only it solves, more
# lengthens every plan that fails anyway: the sample's bookshelf_tall 2 and cage 20, which
# the 10 s of a fast day solved, are not solved within it.
RRT_STATES = 300_000
# iterations of the CHOMP run whose path seeds, about 2 ms each. More delays the later last
# resorts: on the sample a longer CHOMP run cost more than RRT-Connect's path after it.
CHOMP_ITERATIONS = 100
# m: how far the hand backs off a tight goal along its axis for an approach path, nearest
# first. Farther leaves an easier pose to reach but a longer straight approach to certify.
# Introduced with the approach path (scripts/bench_mbm.py). Swept once, side by side on the
# 134 sample problems that reach the last resorts (scripts/compare_checkouts.py --records
# docs/mbm/records.csv --min-seeds 5): (0.04, 0.08, 0.12) gave the tuning classes 7.9 ms
# more mean planning for 12.2 ms shorter mean motion, the checking classes none for 8.8 ms
# longer; (0.08, 0.12, 0.18) tuning 10.6 ms less for 8.7 ms longer, checking 1.3 ms less
# for 12.5 ms longer. Neither gains on both: these stay.
APPROACH_DISTANCES = (0.06, 0.1, 0.15)
# iterations of the multi-start that plans to a backed-off pose, all of them for its first
# round (its own seeds and its covering sphere path; MultiStartOptions.explore_share 1):
# no bold runs, no later rounds. The pose in front of a slot is the easy part, and a plan
# to it that the first round does not find is no longer easy: the main plan's own sphere
# paths come next. Every one of the sample's 58 plans to a backed-off pose that succeeded
# did so in its first round (tuning classes 41, at most 15 seeds and 160 iterations,
# bookshelf_small 15; checking classes 17, all in bookshelf_thin), as did the 7 of two
# sets of problems nobody had planned (`make_cross_problems.py --shift 23` and 61; at most
# 36 seeds and 275 iterations, --shift 61's bookshelf_tall 43, so the first round keeps
# its 300); the three that failed (bookshelf_tall 2 and 44, --shift 23's box 7) spent
# 0.24-0.33 s each in the bold runs and later rounds after it. Until this round the budget
# was 600 with the default share 0.5: the same first round of 300 iterations. That budget
# was swept then, side by side on the 139 sample problems that reach the last resorts
# (scripts/compare_checkouts.py --min-seeds 5): 300 (a first round of 150) took 0.995
# (tuning) and 0.994 (checking) of 600's time per problem at the median, bookshelf_small
# 15's motion 1.55 -> 1.61 s; 150 1.006 and 1.002, bookshelf_small 15 1.55 -> 1.96 s (a
# sphere path instead): a first round shorter than 300 loses the backed-off poses its
# later seeds reach.
APPROACH_BUDGET = 300
# m: the approach path is tried first when the start's body spheres are at least this much
# farther from the scene than the goal's (the goal is the tight end). Larger tries it first
# on fewer problems. Introduced with this order of the last resorts (scripts/bench_mbm.py).
# Swept once, 0 (whichever end is tighter) against 0.05, side by side on the 199 sample
# problems that needed a second seed (scripts/compare_checkouts.py, full records): tuning
# classes 130/130 both, 1.010 of the time per problem at the median, 0.89 s more planning
# in all for 0.53 s less motion (all of it table_under_pick's); checking classes 69/69,
# 1.015, 0.48 s more for the same motions: 0.05 stays.
ROOMIER_START = 0.05
# samples of the sphere sampler's two attempts: on the covering spheres (RNG seed 1), then
# on the relaxed ones (RELAXED_SHRINK, RNG seed 2). More finds more ways at more time per
# failure. The relaxed attempt's 12000 (was 3000) are set by their cost: where they fail,
# 3-4 s on a slow day (0.3 ms a sample since edges are checked by conservative
# advancement), a third of what RRT-Connect's RRT_STATES take, which now come after the
# later rounds. The sampler runs looked at before choosing were mostly cage's, so cage is
# no independent check of this constant. Full sample (scripts/bench_mbm.py, against the
# 3000 of the day before): tuning classes 295/297 both, p99 13.3 -> 7.5 s; checking
# 118/120 -> 120/120; one plan won by RRT-Connect's path instead of 11. The covering
# attempt's 768 (was 1500) are the knee of its run lengths on the tuning classes: of their
# 84 sample problems that reach the last resorts, 61 had a covering path within 672 samples,
# none between 672 and 1600, 12 more by 6000 (RNG seed 1, counted in chunks of 32); 768 is
# 24 chunks. Past the knee the relaxed attempt finds ways sooner. Side by side in one
# process on those 136 problems of all classes, 1500 against 768: every plan the same,
# planning time 0.994 per problem at the median on the tuning classes, 0.960 on the
# checking ones (whose four covering paths between 672 and 1500 samples had not won).
SPHERE_SAMPLES = (768, 12000)
# count: more relaxed sphere-sampler draws, each with a fresh RNG seed (3, 4, ...) and the
# relaxed attempt's samples, right after the first relaxed draw, before the later rounds.
# Whether one draw finds a way, and whether the kernel certifies what it found, is luck of
# that draw: on the hard problems whose covering attempt fails, each had a relaxed path
# within 20000 samples for some seed but not for every seed (stop 22's run-length
# distribution). Set by cost: about 2.4 s a failed draw when they came after the later
# rounds, so four of them cost what RRT_STATES does; at RANGE_SHARE 0.1 a draw costs a
# third to a half of that, less than the later rounds (1-2 s) it now comes before. Not
# swept. Full sample (scripts/bench_mbm.py, against none, after the later rounds): tuning
# classes 294/297 -> 297/297 (bookshelf_tall 2 and 44, bookshelf_small 44: 9-14 s instead
# of failing after 20-22), checking 120/120 both (cage 13 and 15, RRT-Connect's before,
# 8.5 and 10.6 s instead of 11.3 and 18.2). Moved before the later rounds with RANGE_SHARE
# 0.1: see RANGE_SHARE. Restarts measured instead (`scripts/sphere_run_lengths.py
# scenes/mbm_panda --seeds 12`: samples until the first relaxed path on the problems whose
# covering draw finds none, exact for any budgets within the same total): on the tuning
# classes (19 problems) Luby's restarts with a unit of 512, 1024 or 2048 samples spent
# 63072, 78240 and 64640 samples in all and doubling budgets from 2048 56096, against these
# 12000-sample draws' 79424 (three problems' long runs: bookshelf_tall 2 and 44,
# bookshelf_small 53); on the checking classes (38) every restart schedule spent more,
# 44736 to 81728 against 41024, their first relaxed draws mostly finding a way within 2300
# samples. Not adopted: no schedule is better on both.
SPHERE_RETRIES = 4
# states at which a found path is sampled before it is shortened and refitted as a seed,
# and of the straight approach joined to it. More follows the path more closely, costs a
# larger refit. Not swept.
PATH_SAMPLES = 64
APPROACH_SAMPLES = 16

# --- result -------------------------------------------------------------------------------

# count: uniform samples of the smoothness metric (`PlanResult.final_smoothness`, in the
# benchmark's records) and of a failed plan's file (a success writes its certified
# polyline). More gives a finer record, a larger file. Not measured: since the first version.
OUTPUT_SAMPLES = 100

# --- validation and certificate -----------------------------------------------------------

# rad: largest joint step between neighbouring states of the dense check, whose polyline is
# what is certified and written. The certificate proves the motion between the states, so
# the step trades cost, not safety: larger measures fewer states but bounds each segment's
# motion more loosely (more bisection near obstacles), along a polyline farther from the
# smooth trajectory (its chord error grows with the step squared). Side by side on every
# 3rd sample problem (`scripts/compare_checkouts.py`), chosen on the tuning classes: 0.02
# took 0.954 of 0.01's time per problem at the median (checking classes 0.950), with
# 133/138 motions the same; 0.04 took 1.007 of 0.02's (checking 1.031).
CHECK_MAX_STEP = 0.02
# count: fewest states of the dense check's grid (uniform in time, refined until no joint
# step exceeds CHECK_MAX_STEP); 9 in 10 sample plans keep this many. Fewer measure fewer
# states where the step allows it, but bound each segment's motion more loosely. Side by
# side on every 2nd sample problem (`scripts/compare_checkouts.py --every 2`), 200/207
# motions the same each time: 128 took 0.949 and then 0.985 (tuning classes) and 0.972 and
# 0.998 (checking) of 256's time per problem at the median in two runs, 64 0.994 and 1.000:
# within the two processes' drift, so the first version's 256 stays.
CHECK_MIN_STATES = 256
# count: a trajectory that needs more dense states than this fails the check. Larger admits
# faster-varying trajectories at a longer check. Not measured: a guard against runaways.
CHECK_MAX_STATES = 20000
# rad: how far past a joint limit a checked state may be. Not measured: a rounding allowance.
CHECK_LIMIT_TOL = 1e-9
# rad (max-norm): how far a trajectory's ends may miss start and goal. Not measured: a
# rounding allowance.
ENDPOINT_TOL = 1e-6
# rad (max-norm): a trajectory that meets its start and goal this closely is left as it is
# by the optimizer's end correction (`meet_ends`): a correction's own rounding leaves a
# residual of about 1e-16, so a certified plan taken up again (a warm start) is not
# changed by a correction of that rounding. Not measured: a rounding allowance.
ENDS_ROUNDING = 1e-12
# m: clearances below it are made exact, and it is the sphere bounds' default `near` (a link
# whose ball is nearer has its spheres measured). Larger costs more exact distances per
# check for a reported clearance that is exact over a wider range. Side by side on all 417
# sample problems (scripts/compare_checkouts.py --every 1), every motion the same: 0.01
# took 1.025 (tuning) and 1.029 (checking) of 0.02's time per problem at the median, +3.0
# and +2.1 ms mean (the looser ball bounds bisect more); 0.04 0.978 and 0.995, -0.7 and
# -0.4 ms (a wash): 0.02 stays.
EXACT_BELOW = 0.02
# count: collision models kept for reuse, those of the most recent (robot, scene) pairs.
# More holds more memory, fewer rebuilds for a caller that alternates scenes. Not measured.
SHARED_MODELS = 8
# m, ratio, count: the compiled convex-hull bounds' GJK (`hull_bounds`) stops once its lower
# bound is within HULL_TOLERANCE or HULL_RELATIVE of its simplex's distance (an upper
# bound), or after HULL_ITERATIONS. Tighter costs iterations for bounds that the
# certificate adds against a far coarser motion bound; the bound is a lower bound at any
# setting. On the pairs the spheres leave unclear in five plans' checks, 1e-3 took 0.5-0.8
# of the time of 1e-7 m alone; 64 iterations only cap near-parallel faces' slow
# convergence. Not swept further.
HULL_TOLERANCE = 1e-7
HULL_RELATIVE = 1e-3
HULL_ITERATIONS = 64
# m: a certified clearance exceeds this. Larger refuses closer grazes (more bisection).
# Ten times coal's GJK tolerance; not swept.
CERTIFICATE_TOLERANCE = 1e-5
# count: bisections of one polyline segment, 2^-24 of a CHECK_MAX_STEP step. More settles
# closer grazes at more distance queries. Not measured.
CERTIFICATE_MAX_DEPTH = 24
# count: states added by bisection in one certificate, at most: a work bound, deterministic
# unlike a deadline. More certifies harder motions, a failure costs more. Not measured.
CERTIFICATE_MAX_SPLITS = 20000
# count: (segment, pair) entries of lowest bound whose ends may be made exact for the
# reported certified clearance (not the verdict). More tightens it at more mesh distances.
# Not measured.
CERTIFICATE_TIGHTEN = 64
# m: how much more than the convex hulls' distance a mesh query is expected to find; the
# certificate queries the meshes only for a segment that this much more at both ends
# would certify, and bisects the others at once (any bound it skips is only a tighter one
# it does without: the certificate stays sound, a larger gain only queries more). Over
# the mesh queries of every 5th sample problem's plan the meshes' distance exceeded the
# hulls' by 45 um at most on the tuning classes (2838 queries) and 26 um on the checking
# ones (1497; 0 at the median in both: the Panda's collision meshes are nearly convex
# where they come close): twice the tuning classes' largest. Mesh queries per plan, every
# 4th problem: 41.0 -> 9.3 (tuning), 131.6 -> 25.0 (checking), the plans the same.
CERTIFICATE_MESH_GAIN = 1e-4

# --- refinement ---------------------------------------------------------------------------

# count: bisections within which the certificate must settle a candidate, else it is
# rejected: it grazes an obstacle, and settling it could cost more than the whole
# refinement. More accepts closer candidates at a higher cost. A work bound, so the outcome
# does not depend on the machine's speed. (The trial of a path found by another planner
# has its own, TRIAL_MAX_SPLITS.) Swept against 50 and 100, every 3rd problem side by side
# (`scripts/compare_checkouts.py --every 3`): 50 took 1.013 (tuning) and 0.996 (checking)
# of the time per problem at the median, with 13 motions changed, 12 longer; 100 1.018 and
# 1.006, 5 changed, 4 longer. A verdict that runs into the bound (18 ms on bookshelf_small
# 9) is rare; fewer splits refuse candidates the certificate would settle. 200 stays.
REFINE_MAX_SPLITS = 200
# count: the same bound for the trial of a path found by another planner as it is, before
# its first step (`CollisionChecker.verdict` through `Planner._check`;
# `Run.seed_failure_counts`). Refusing a shrink costs nothing but its gain; refusing a
# last resort's path that grazes costs at least a quantum of iterations, which may push
# it into a collision near a grasp, and often the next draw (tens to hundreds of ms). A
# split costs 30-40 us of mesh and sphere queries on the sample, so TRIAL_MAX_SPLITS
# bounds a trial near 30-40 ms: about what one quantum and a short draw cost. Without a
# bound a grazing sphere path took 3 s to settle (table_pick 22, an earlier round). At
# REFINE_MAX_SPLITS (as before) the sample's plans had one trial refused undecided (cage
# 20, 242 splits and 8.6 ms to settle; refused, four more draws, 0.6 s), the plans to its
# pose goals six (bookshelf_small 5 and 53, cage 1, 23, 29, 37: 230 to 644 splits, 8.6 to
# 26.7 ms; bookshelf_small 5 then took 5.5 s and the exact-mesh RRT-Connect). Every one
# of them settles within 1000; no trial of either set needs more. Not swept further.
TRIAL_MAX_SPLITS = 1000
# count: a verdict (`CollisionChecker.verdict`: a refinement's candidate, a path tried as
# it is) first tests every VERDICT_STRIDE-th state of its grid, deepest penetration first,
# before the spheres at every state: a refused candidate mostly collides over a run of
# states. Speed only: the verdict is the same. Side by side on all 417 sample problems
# (scripts/compare_checkouts.py --every 1), every motion the same: 4 took 1.016 (tuning)
# and 1.025 (checking) of 8's time per problem at the median, +1.7 and +1.6 ms mean; 16
# 1.002 and 1.024, +1.6 and +4.9 ms: 8 stays.
VERDICT_STRIDE = 8
# share of the expansion: the search on the shrink factor r tries 1 - SHRINK_FIRST_STEP
# first, then doubles the step toward the line while the certificate holds (0.75, 0.5, 0),
# and after the first failure bisects to an interval SHRINK_RESOLUTION wide. Plans are
# mostly shrunk by little (on the tuning classes four in five keep r >= 0.75), and one that
# cannot be shrunk costs one or two certificates; a finer resolution costs more of them.
# Measured on every 12th problem of the sample: 18.6 ms median for 3.4% shorter motions.
SHRINK_FIRST_STEP = 1.0 / 8.0
SHRINK_RESOLUTION = 1.0 / 16.0
# ratio: a plan whose full-speed duration exceeds the straight line's by this factor has its
# path shortcut, refitted and optimized (at most SHORTCUT_ITERATIONS iterations) until
# certified, kept where TOPP-RA finds it faster. Smaller spends its 10-40 ms (the refit and
# its certificates; the compiled shortcut itself 1-8 ms, on five table_under_pick and cage
# plans) on more plans. Measured when introduced on every 12th problem (table_under_pick
# motions 1.69-3.60 s, the shrink alone 1.70-3.60 s). Swept once the shortcut was compiled
# on the spheres (`sphere_rrt.shortcut_path`), every 3rd sample problem side by side against 1.3
# (scripts/compare_checkouts.py), by the refinement's rule (a millisecond of planning counts
# as one of motion): 1.15 shortened 3 of the tuning classes' 98 motions, by 3.6 ms a
# problem on average, for 3 ms more planning (sums 5.5 -> 5.8 s; checking classes 1 of 40,
# sums 4.2 -> 4.1 s); 1.05 shortened 10, by 9.9 ms a problem, for 11 ms more (median
# planning 26 -> 37 ms; checking 10 of 40, 23 ms less motion for 15 ms more). Washes on
# the tuning classes, which decide. 1.05 with the refit skipped unless the shortcut's
# kernel seed promises RefineOptions.min_gain by TOPP-RA's proxy: the same 20 motions,
# for 4 ms more planning a problem (sums 4.9 -> 5.3 s), but the tuning classes' median
# planning time 26 -> 34 ms (the shortcut and its seed, 4-10 ms, now on most plans near
# the median). 1.3 stayed: the median planning time is the product's own target. Swept
# again with the joint-wise shrinks and the new way (refine.redrawn), which it also gates,
# on all 417 problems, one warm process (`scripts/bench_refine.py --every 1 --vary
# detour=1.15,1.2,1.5`, mean motion and mean refinement against 1.3's 1.5520 s and 27.2
# ms on the tuning classes): 1.15 1.5462 s for 30.7 ms, 1.2 1.5477 for 27.2, 1.5 1.5600
# for 22.9; the median refinement 15.6-16.4 ms at every value. By the rule, 1.2 gives 4.3
# ms less motion for no more planning, 1.15 5.8 for 3.5 more: 1.2. The checking classes
# agree (1.6294 s and 39.4 ms at 1.3; 1.2 1.6203 for 41.0, 1.15 1.6150 for 43.5, 1.5
# 1.6421 for 37.0). Again with the smoother refits (REFIT_VIA), 1.15 against 1.2, all 417
# side by side (scripts/compare_checkouts.py --every 1): tuning classes 1.5 ms more mean
# planning for 1.5 ms shorter mean motion (a wash), checking 1.5 ms less for 2.5 ms
# shorter: 1.2 stays.
DETOUR = 1.2
# iterations, at most, of the optimizer run that certifies the refinement's refitted
# shortcut and its new way (`RefineOptions.shortcut_iterations`). Swept once, every 2nd
# sample problem, one warm process (`scripts/bench_refine.py --every 2 --vary
# shortcut_iterations=15,45`): on the tuning classes 15, 30 and 45 gave the same motions
# (mean 1.5370 s) for 18.6, 18.9 and 19.0 ms of mean refinement; on the checking classes
# 15 gave 1.6922 s against 30's 1.6503 (2.5 ms less refinement), 45 the same as 30 for
# 1.5 ms more. 30 stays.
SHORTCUT_ITERATIONS = 30
# count: samples of each of the refinement's new sphere-sampler paths (refine.redrawn), at
# most (RefineOptions.redraw_samples): the relaxed draws of the last resorts mostly found a
# way within 2300 samples on the checking classes, and a draw that takes longer is
# dropped, not waited for. Against 256 and 512 on all 417 sample problems, one warm
# process (`scripts/bench_refine.py --every 1 --vary redraw_samples=256,512`): on the
# tuning classes 2.9 ms less mean motion than 512 for 1.9 ms more mean planning, on the
# checking classes 14 ms for 6.3 (RefineOptions).
REDRAW_SAMPLES = 2048
# the first RNG seed of those paths: past the last resorts' own draws (seeds 1 to
# 2 + SPHERE_RETRIES), so no redraw repeats a path the plan already tried. Not tuned.
REDRAW_SEED = 101
# share of the expansion kept by the repair (`refine.repaired`, off unless
# RefineOptions.repair_iterations asks for it): the refined plan's deformation halved, past
# the obstacle that stopped the shrink, then optimized until certified. Not swept.
REFINE_REPAIR_SHRINK = 0.5
# count: TOPP-RA grid of `optimal_duration`, the refinement's proxy (a comparison, not the
# timing). Finer is a closer comparison at more cost (0.5 ms a call at 100). Swept on every
# 3rd sample problem side by side against 100 (scripts/compare_checkouts.py): 50 took 0.982
# and 0.991 of the time per problem at the median on the tuning classes in two runs
# (checking 0.985 and 1.008), 3 of their 98 motions 0.8-1.1% shorter (checking: 2 of 40,
# 0.01% longer); 25 took 1.007 (checking 1.017) and lengthened table_under_pick's motions by
# 0.28 s in all. 100 stays: 50's saving is within the machine's noise.
PROXY_GRIDPOINTS = 100
# count: states of `velocity_duration`, the measure of a detour (DETOUR). Within 1e-5 of
# 4000 states on five sample plans.
PROXY_SAMPLES = 400

# --- timing -------------------------------------------------------------------------------

# rad (joint-space norm): how far the timed path may leave the input path. Larger could cut
# corners more (a shorter motion), farther from the certified path. 3e-3 and 1e-2 (then
# the tighter ones of TIMED_DEVIATIONS) timed every 4th sample plan (105) to the same
# motion times to 1e-4 s: the kernel paths' spline fits are exact well within 1e-3, so it
# is no lever on them.
DEFAULT_MAX_DEVIATION = 1e-3
# rad: deviations tried in turn where the timed samples fail the certificate, each about a
# quarter of the one before: closer fits follow the certified path. Not measured.
TIMED_DEVIATIONS = (DEFAULT_MAX_DEVIATION, 2.5e-4, 6e-5)
# count: positions sampled from a callable path for its spline fit. More resolves finer
# detail (up to a quarter as many knot intervals) at a costlier fit. Not measured.
CALLABLE_SAMPLES = 2001
# count: knot intervals of the coarsest least-squares fit tried (then doubled). Not measured.
FIT_MIN_INTERVALS = 8
# ratio: error reduction per knot doubling that marks a path as smooth at that scale (in
# theory a smooth path's quintic fit gains 2^6 = 64). Larger calls more paths kinked, which
# are low-passed on the coarsest fit within the deviation. Not measured.
FIT_SMOOTH_GAIN = 16.0
# rad: a fit this close is exact enough. Not measured: smooth paths reach it.
FIT_FLOOR = 1e-8
# relative: how far a re-stretch of a timed motion whose output grid still sees a peak
# ratio |v|/v_max, |a|/a_max or |j|/j_max above 1 goes beyond what that peak asks for.
# Larger stretches more at once. Not measured.
TIMING_LIMIT_TOL = 1e-4
# relative: the time stretch beyond the one that brings the check grid's peaks to the
# limits, so the output samples and their finite differences stay below the limits (a
# controller such as libfranka's refuses a command past one). Measured with a grid 20 times
# finer than the output and finite differences at 1 ms: without it, 113 of 138 timed sample
# plans (every 3rd) peaked above a limit between samples (by up to 5.6e-7) and 8 in their
# finite differences (7.6e-8), 10 on their own grid; with 1e-5, none; with 1e-4 none either,
# and of 120 timed polylines with sharp corners (sample plans at 6 and 12 waypoints, every
# 7th problem) none in their finite differences (79 peaked above between samples before,
# up to 1.2e-3, 3 in their finite differences; now 4, up to 9.2e-4). 1e-4 leaves ten times
# the headroom 1e-5 does, for 1e-4 of the motion time (0.15 ms on 1.5 s).
TIMING_MARGIN = 1e-4
# count: the check grid is at least this many times finer than the returned one. More
# catches more peaks between output samples at a denser evaluation. Not measured.
TIMING_CHECK_REFINE = 4
# rad: TOPP-RA's grid is fine enough that 0.5 |p''| ds^2 stays under this (`path_gridpoints`).
# On 20 sample plans (three per class), 1e-5 instead of 1e-6 took 0.66 of the timing's time
# (a third of the grid points) for motions 0.04% longer at the median, 0.21% at most; 1e-4
# took 0.55 for 0.09% (0.60% at most). The final stretch keeps every limit either way.
TOPPRA_MAX_ERROR = 1e-5
# count: cap on TOPP-RA's path grid. More resolves tighter corners at a longer solve. Not
# measured.
TOPPRA_MAX_GRIDPOINTS = 20000
# averaging widths tried for the jerk bound, in units of 2 max(a_max/j_max); the fastest
# result is kept, each width costing a smoothing and a check. A narrower window delays less
# but needs a larger stretch for the jerk. Of (1.0, 1.25, 1.5, 2.0, 3.0), 1.0 won on every
# one of 20 sample plans (problems 3, 6, 9 of each class); 0.75 beside it gave motions
# 0.07% shorter at the median, never longer, there and on problems 4, 7, 10 of each class
# (alone, 0.75 was up to 9% longer, 0.5 up to 24%), at 0.88 of the five widths' time.
JERK_WINDOWS = (0.75, 1.0)
# rad: start and goal this close are timed by the minimum-jerk profile, where TOPP-RA is
# not controllable. Larger times more motions that way (not time-optimal). Not measured.
TINY_MOTION = 1e-4

# --- manipulation: IK, straight hand motions, held objects --------------------------------

# steps of damped least squares (`ik`): after IK_STALL_AFTER steps, an error that fell by
# less than a factor IK_STALL_GAIN over IK_STALL_SPAN steps has stalled (held at a joint
# limit) and ends the search. Earlier or stricter gives up sooner on slow solves. Not
# measured.
IK_STALL_AFTER = 30
IK_STALL_SPAN = 10
IK_STALL_GAIN = 0.99
# m and rad: IK solutions meet the target this closely (a pose goal's test: 1 mm and
# 0.01 rad). Tighter costs more steps. Not measured: a fifth of the test's tolerance.
IK_POSITION_TOL = 2e-4
IK_ROTATION_TOL = 2e-3
# count: IK seeds tried (the start first, then uniform within the limits), and distinct
# collision-free solutions kept (the nearest is planned to). More costs IK time, which
# counts as planning time: lowered from 32 and 8 with the pose-goal benchmark
# (`scripts/bench_mbm.py --pose-goals`), then seeds from 16 to 8: on the five tuning
# classes as many plans certified (293/297), median planning time 0.71 of 16's, the same
# median motion time (1.432 s against 1.431); checked on bookshelf_thin and cage: 118/120
# both, 0.71 of the time, motions 0.5% longer at the median.
IK_SEEDS = 8
IK_SOLUTIONS = 4
# count: while none of IK_SEEDS gave a collision-free solution, more seeds up to this many.
# On the sample's pose goals whose 16 seeds found none, 256 found one for 11 of the first
# 12 (0.04-0.2 s each); a truly blocked pose costs about 0.3 s before it is refused.
IK_MORE_SEEDS = 256
# steps per IK seed, the damping of its least-squares step, and its largest joint change
# (rad). More steps and larger steps reach far poses sooner, larger damping is steadier
# near singularities. Not measured: introduced with the pose goals.
IK_ITERATIONS = 200
IK_DAMPING = 1e-4
IK_STEP = 0.2
# null-space steps that try to move a colliding IK solution clear, the margin (m) by which
# the body spheres are pushed off the scene, and the largest joint change of one step
# (rad). More steps repair more, at more time. Nothing records a sweep of the values; the
# repair raised the pose-goal sweep from 359 to 384 of 417 plans.
REPAIR_STEPS = 60
REPAIR_MARGIN = 0.01
REPAIR_STEP = 0.05
# m between the poses of a straight hand motion solved exactly; the polyline between them
# is certified. Smaller costs more solves. Not measured.
CARTESIAN_STEP = 0.005
# rad: a larger joint jump between two poses CARTESIAN_STEP apart means a singularity, and
# the motion is refused. Not measured.
CARTESIAN_MAX_JOINT_STEP = 0.1
# norm of log6(error) (~10 um and ~1e-5 rad): how closely each pose is met. Not measured.
CARTESIAN_POSE_TOL = 1e-5
# damping of the straight motion's least-squares step and its largest joint change (rad):
# damped and step-limited near wrist singularities. Not measured.
REACH_DAMPING = 1e-3
REACH_STEP = 0.1
# m: edge of the cells whose circumscribed spheres cover a held primitive (its smallest
# side, clipped to this range). Below 20 mm a small part would need dozens of spheres;
# above 50 mm the spheres bulge past the faces by more than the arm's own
# (scripts/fit_spheres.py allows the arm 20 mm).
CELL_RANGE = (0.02, 0.05)
# m: the finger pads close this far below a grasped object's top. Deeper holds more of the
# object, nearer what it stands on. Not measured.
GRASP_DEPTH = 0.03

# --- sampling: OMPL's RRT-Connect and the sphere sampler ----------------------------------

# rad between the checked states of an RRT-Connect motion. Larger checks fewer states and
# may step over a thin obstacle. Not measured: the dense check's first step (0.01).
MOTION_RESOLUTION = 0.01
# states per batched sphere-bound call, and of a motion's first batch (its end and
# coarsest midpoints, which catch most colliding motions). Larger batches cost less per
# state but check past a collision. Not measured.
MOTION_CHUNK = 128
MOTION_FIRST_CHUNK = 8
# count: via points evenly spaced along a sampled path (ends included) for its kernel
# refit as a last resort's seed (`sampling.kernel_seed`). More follows the path more
# closely; fewer smooths it (the Gaussian's width, 0.1 of the normalized time, against a
# spacing of 1/(N_VIA - 1): nearer via points bend the refit back and forth between them).
# Swept side by side on the 134 sample problems that reach the last resorts
# (scripts/compare_checkouts.py --records docs/mbm/records.csv --min-seeds 5, the
# refinement's refits with the same count), against 16: on the tuning classes 24 failed 2
# plans and took 1.44 of the time per problem at the median; 12 took 0.971 of the time, mean
# planning 3.8 ms less and mean motion 25.9 ms shorter; 10 11.0 ms more for 34.5 ms
# shorter; 8 7.9 ms more for 50.3 ms shorter; 6 failed one plan, 81.5 ms more. On all 417
# problems 8 raised the 99th percentile of planning time from 404 to 508 ms (refits that
# miss a narrow way, more draws), so the last resorts take 12 and the refinement, whose
# paths are already known free, its own REFIT_VIA. Both together, against 16 for both, all
# 417 problems: tuning classes 0.4 ms less mean planning for 17.6 ms shorter mean motion,
# checking classes (cage, bookshelf_thin) 4.6 ms less for 24.2 ms shorter. The approach
# path alone at 16 (its entry into a slot), on the 134: tuning classes 12.3 ms more mean
# planning for 2.0 ms longer mean motion, checking 0.5 ms less for 10.6 ms longer: one
# count serves every last resort.
N_VIA = 12
# count: the via points of the refinement's refits (`refine.shortcut_refit`, `redrawn`):
# its shortcut and its new way, both drawn on free spheres, are refitted smoother. Alone
# (the last resorts at 16), all 417 sample problems: tuning classes 1.9 ms more mean
# planning for 12.2 ms shorter mean motion, checking classes 1.2 ms more for 34.6 ms
# shorter; see N_VIA for both together. Then 6 and 10 against 8 (N_VIA 12), all 417: on the
# tuning classes 6 took 4.1 ms more mean planning for 11.8 ms longer mean motion, 10 3.6
# ms more for 3.2 ms longer; the checking classes agree (6: +0.1 ms, +4.2 ms; 10: +1.7
# ms, +19.2 ms): 8 stays.
REFIT_VIA = 8
# rad (max-norm): within this of the start or goal a sphere may penetrate as deep as it does
# there, fading to zero. Larger tolerates more overlap near a tight grasp. Not measured.
RELAX = 0.3
# share of the joint box's diagonal (about 7.5 rad for the Panda): the sphere sampler's
# extension range. Longer edges explore open space in fewer samples; in a narrow passage
# nearly every long edge is blocked after costing many state checks (on cage 20, 28 a random
# extension at 0.2: 97% of the search). Was 0.2, OMPL's default. The sampler alone, on the
# 63 sample problems whose plans used its paths (covering attempt, then the relaxed one if
# that failed; time until a path, one warm process): tuning classes (40), 0.2 / 0.1 / 0.05
# / 0.025: sum 4.16 / 2.45 / 0.86 / 0.84 s, no path 2 / 2 / 0 / 0; checking classes (23):
# 5.18 / 2.47 / 1.33 / 1.30 s. Planned, side by side on the 136 problems needing five seeds
# or more (scripts/compare_checkouts.py --records docs/mbm/records.csv --min-seeds 5), with
# the relaxed retries (SPHERE_RETRIES) before the later rounds: at 0.05 two tuning
# problems failed (bookshelf_tall 2, bookshelf_small 44: the shorter range's draws found
# ways the kernel could not certify), at 0.1 none did; tuning 0.982 and 0.956 of the time
# per problem at the median in two runs, checking 0.958 and 0.923. Shorter than 0.1 finds
# ways sooner but not ones the optimizer certifies more often.
RANGE_SHARE = 0.1
# m: each tree of the sphere sampler starts as the chain of its end's hand backed off
# along its approach axis (`cartesian.retreat_chain`), one pose every RETREAT_CHAIN_STEP
# up to RETREAT_CHAIN_LENGTH, as far as the spheres clear the chain's edges: a goal (or
# start) in a shelf slot or a box is left along the hand's axis, a coordinated motion of
# all joints that uniform samples almost never find. The length is the farthest approach
# distance (APPROACH_DISTANCES) rounded up to whole steps; steps of 4 cm, each pose one
# short solve (0.07 ms at the median with the compiled `ik`, 0.3 ms before it), find as
# much as exact ones of 2 cm (below). Not swept;
# measured against no chain. Samples until the first path over the draws in their order
# (the covering one, then relaxed ones with RNG seeds 2-4; exact on any machine), on the
# 134 sample problems that reach the last resorts: tuning classes 105568 -> 36960 in all,
# median 128 -> 32, the covering draw finding a way on 78 of 87 instead of 67; checking
# classes 64288 -> 55680, median 1184 -> 768, covering 24 of 47 instead of 17 (an exact
# chain of 2 cm steps: 32704 and 54240, the same within the draws' luck, at five times the
# solve time). Plans side by side on all 417 (scripts/compare_checkouts.py --every 1):
# tuning classes 20.6 -> 18.4 s of planning in all (bookshelf_tall 44 1.49 s and 2 0.57 s
# faster), mean planning -7.2 ms, mean motion +4.2 ms (57 ways changed: 24 shorter, 33
# longer), 1.007 of the time per problem at the median; checking classes 13.0 -> 13.3 s,
# +2.0 ms, motion +20.7 ms (31 ways changed, 14 shorter, 17 longer: cage's relaxed paths,
# each +-0.4 to 0.95 s, so within their spread), 0.996. On problems nobody had planned,
# --shift 61's box 29, which no earlier code planned (53 seeds, 6.2 s), is planned in 1.2
# s.
RETREAT_CHAIN_LENGTH = 0.16
RETREAT_CHAIN_STEP = 0.04
# norm of log6(error) (1 mm, 1 mrad): how closely each pose of the retreat chain is met. A
# chain pose is a tree node whose edges the spheres judge, not a pose the plan must meet,
# so a loose fit serves; 1e-4 stalls near the wrist singularity some grasps sit at.
RETREAT_CHAIN_TOL = 1e-3
# count: random samples before the sphere sampler gives up, when not given
# (SPHERE_SAMPLES are the last resorts'). Not measured.
SPHERE_RRT_MAX_SAMPLES = 20000
# count: samples per compiled call between time-limit checks (about 5 ms). Larger overruns
# a deadline by more. Lowered from 256 when the last resorts came to stop at the deadline.
SPHERE_RRT_CHUNK = 32
# count: samples per compiled call of a sphere-sampler draw in the background
# (multistart.SphereDraws): between calls it takes the GIL back, and waits for it up to
# the interpreter's switch interval (5 ms) while the optimizer runs; larger calls wait
# less often. The planner's deadline is checked between calls, and the caller that waits
# for a draw halts it at the deadline within a sample.
BACKGROUND_CHUNK = 256
# count: background threads drawing the sphere sampler's paths ahead (SphereDraws, when
# MultiStartOptions.background_draws asks for them). Two let a failing draw (seconds)
# and the next one run side by side; see background_draws for both counts' figures. With
# background_draws off, only the refinement's one redraw (RefineOptions.redraws) is drawn
# ahead, and 1 and 2 do the same work: side by side on all 417 sample problems
# (scripts/compare_checkouts.py --every 1), 1 took 1.017 (tuning) and 1.034 (checking) of
# 2's time per problem at the median, +2.5 and +5.0 ms mean, every motion the same: the
# noise of one such run.
SPHERE_DRAW_THREADS = 2
# count: the sphere sampler's next draws started in the background while one is drawn in
# the caller's thread or awaited (`SphereDraws.__getitem__`): the covering draw fails on
# most problems that reach it in a cage, and the relaxed draw after it is then under way
# on the other core (the compiled search releases the GIL). Each draw is the same path in
# any thread, so every plan is the same. Side by side on the 134 sample problems that
# reach the last resorts (scripts/compare_checkouts.py --records docs/mbm/records.csv
# --min-seeds 5, one warm process each), against none: 0.980 (tuning) and 0.962
# (checking) of the time per problem at the median, sums 8.1 -> 7.6 s and 8.1 -> 7.3 s,
# p95 313 -> 239 ms, every motion the same. 2 against 1 (three compiled threads on two
# cores): 1.032 and 1.085, so 1.
SPHERE_PREFETCH = 1
# count: random shortcut attempts on a found path, after the greedy pass. More gives
# shorter paths at more time (little now: an edge found blocked is not checked again).
# Side by side on all 417 sample problems (scripts/compare_checkouts.py --every 1), 50
# against 200 on the tuning classes: 1.6 ms more planning per problem for 1.5 ms less
# motion, a wash by the refinement's rule; checking classes 3.8 ms more for 7.9 ms less.
# 200 stays. A relaxed path's vertices shortcut under the covering spheres instead of its
# own relaxed ones (side by side on the 134 problems that reach the last resorts,
# scripts/compare_checkouts.py --min-seeds 5): tuning classes +3.0 ms mean planning for
# +5.7 ms mean motion, checking +5.0 ms for +156 ms (cage's ways stay long): its own stay
SPHERE_RRT_SHORTCUTS = 200
# count: partial shortcuts (two random points anywhere on the path joined straight) after
# the vertex shortcuts. More cuts the sampler's corners closer to a locally shortest path,
# each cut costs an edge check (1.6-11 ms for the 200 on a found path). Swept side by side
# on all 417 sample problems (scripts/compare_checkouts.py --every 1, full records: the
# draws of the last resorts and of the refinement's shortcut and new way), chosen on the
# tuning classes by the refinement's rule (a millisecond of planning for one of motion):
# 100 cost 1.1 ms more planning per problem for 2.8 ms more motion (the shorter search's
# longer paths take more optimizing), checking classes 5.6 ms less for 38.9 ms more; 400
# cost 3.9 ms more for 0.6 ms less motion, checking 9.6 ms more for 8.0 ms more: 200 stays
SPHERE_RRT_CORNER_CUTS = 200
# m: a corner cut keeps this much clearance beyond the covering spheres (their radii grown
# by it, the ends' own depths allowed as in the search). A shortest path grazes what it
# rounds; the kernel's refit of the path and the optimizer's steps need room beside it.
# Swept once, side by side on the 199 sample problems that needed a second seed
# (scripts/compare_checkouts.py, full records, against 0.02): 0.01 took 1.008 of the time
# per problem at the median on the tuning classes, 1.08 s more planning in all for 0.11 s
# less motion, and 0.988 on the checking classes, 0.18 s less for 0.76 s less; 0.03 took
# 1.027 (tuning: 0.98 s more for 0.75 s more motion) and 1.030 (checking: 0.03 s less
# for 0.25 s less). Chosen on the tuning classes: 0.02 stays.
SPHERE_RRT_CUT_MARGIN = 0.02
# m off every radius for the relaxed model: half the bulge the sphere fit allows the arm's
# spheres beyond the meshes (scripts/fit_spheres.py ARM_TARGET, 20 mm), so the spheres hug
# the meshes about as much as they overshoot them. Larger opens narrower ways whose paths
# graze the meshes more, which the optimizer and the certificate settle. A run seeded by
# such a path is judged by the meshes once its covering spheres penetrate less than
# PlannerOptions.validate_slack plus this (`Planner.start`'s `grazes`), not the slack
# alone, which its narrow way may never let it reach. Side by side on the 136 sample
# problems that reach the last resorts (scripts/compare_checkouts.py --min-seeds 5), against
# the slack alone: tuning classes 89/89 both, 0.978 of the time per problem at the median,
# 0.14 s less planning in all for 0.02 s more motion; checking classes 47/47, 0.984, 0.34 s
# less for 0.28 s less motion. With pose goals, bookshelf_tall 2 took 0.7 s from a relaxed
# path instead of 3.0 s from the exact-mesh RRT-Connect. Swept on all 417 sample problems
# side by side (scripts/compare_checkouts.py --every 1): 0.0075 took 1.005 (tuning) and
# 1.025 (checking) of 0.01's time per problem at the median, +0.3 and +12.3 ms mean
# planning for +0.8 and +16.1 ms mean motion; 0.015 1.016 and 1.017, tuning -7.0 ms for
# +0.9 ms (its tail shorter, its median longer), checking +5.0 ms for +10.1 ms. The
# checking classes disagree with the tuning classes' one gain: 0.01 stays.
RELAXED_SHRINK = 0.01
# m: no sphere of the relaxed model is smaller (half the smallest fitted).
RELAXED_MIN_RADIUS = 0.01
# m: the most a sphere centre moves between the sphere sampler's checked states: twice the
# smallest radius (RELAXED_MIN_RADIUS), so the spheres of two consecutive states touch
# and none passes through an object between them unseen, however thin the object. Larger
# checks fewer states and may step through a thin object. Side by side on all 417 sample
# problems (scripts/compare_checkouts.py --every 1), twice, against 0.01 (below the
# smallest radius, as before): tuning classes -3.9 and -2.5 ms mean planning for 0.7 ms
# longer mean motion (bookshelf_small 44), checking classes -9.4 and -3.6 ms for none,
# 0.956/0.990 and 0.944/0.996 of the time per problem at the median. 0.015 gained
# nothing (+1.4 and +0.8 ms); 0.03 (past the touching bound) +0.9 ms for +0.9 ms (tuning),
# -9.7 ms for +5.5 ms (checking). Derived, so a smaller relaxed radius checks finer.
WORKSPACE_STEP = 2 * RELAXED_MIN_RADIUS
