"""RRT-Connect over the body spheres, compiled: a seed path in milliseconds, no mesh query.

The sampler sees the robot as its body spheres (which cover the collision meshes) and the
scene as its primitives: a state is free when no sphere enters an object and no two
spheres of a self-collision pair overlap. A whole edge is checked in one compiled call,
at states close enough that no sphere centre moves more than `WORKSPACE_STEP` between
them (from the joints' motion radii), the idea of VAMP without its SIMD. A checked state
clears the states around it that its gaps cover: a link's gap to the scene against that
link's motion, a self pair's gap against only the joints that move one of its links and
not the other (`certificate.pair_weights`). Summing both links' whole motion instead, a
free edge took about 60 state checks in place of about 20 (cage 48, bookshelf_tall 44),
most of them held by a self pair that the joints along the edge hardly move, and a draw
took twice the time for the same path. The search
itself, its trees and its random numbers, runs compiled too, in chunks of iterations, so
a time limit can stop it between chunks without changing what it finds before.

Its path is a seed, not a result: the RKHS optimizer refits it in its kernel and refines it
against the exact meshes until the certificate passes. A relaxed model (`RELAXED_SHRINK`)
takes a little off every radius: narrow passages (into a cage) that the covering spheres
close open up, at the price of paths that may graze the meshes. Near a tight grasp the spheres
(a few mm larger than the meshes) may overlap the scene where the meshes do not; within
`RELAX` rad of the start or goal each sphere may penetrate as deep as it does there,
fading to zero at that distance. Each tree starts as its end's retreat chain, the hand
backed off along its approach axis (`end_chains`, settings.RETREAT_CHAIN_LENGTH): the way
out of a shelf slot or a box is a motion of all joints at once that uniform samples
almost never find.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from concurrent.futures import CancelledError, Future, ThreadPoolExecutor, TimeoutError
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import chain, sdf
from .certificate import pair_weights
from .optimizer.clock import is_past, seconds_left
from .problem import Problem
from .settings import (
    BACKGROUND_CHUNK,
    RANGE_SHARE,
    RELAX,
    SPHERE_DRAW_THREADS,
    SPHERE_PREFETCH,
    WORKSPACE_STEP,
)
from .settings import RELAXED_MIN_RADIUS as MIN_RADIUS
from .settings import RELAXED_SHRINK as RELAXED_SHRINK  # the relaxed model's, named here
from .settings import SPHERE_RRT_CHUNK as CHUNK
from .settings import SPHERE_RRT_CORNER_CUTS as CORNER_CUTS
from .settings import SPHERE_RRT_CUT_MARGIN as CUT_MARGIN
from .settings import SPHERE_RRT_MAX_SAMPLES as MAX_SAMPLES
from .settings import SPHERE_RRT_SHORTCUTS as SHORTCUTS
from .shared import Recent


@dataclass(frozen=True)
class SpherePath:
    """A path of the sphere sampler: `waypoints` (N, dof) from start to goal when `found`."""

    found: bool
    waypoints: np.ndarray
    samples: int
    nodes: int
    time: float
    message: str = ""


class SphereModel:
    """The compiled sampler's view of one problem: arrays for the kinematics, the spheres,
    the scene and the per-sphere penetration allowed at the ends."""

    def __init__(self, problem: Problem, shrink: float = 0.0, allow_ends: bool = True):
        """`shrink` (m) takes that much off every sphere's radius (to MIN_RADIUS at least):
        0 keeps the spheres covering the meshes; see RELAXED_SHRINK. `allow_ends` False:
        no sphere may penetrate anywhere, not even near the ends (with shrink 0, a state
        it calls free is free on the meshes)."""
        robot, scene = problem.robot, problem.scene
        self.problem = problem
        sph = robot.spheres
        radius = np.maximum(sph.radius - shrink, min(MIN_RADIUS, sph.radius.min()))
        ball_joint, ball_centre, ball_radius = robot.link_balls
        run_start, run_size = robot.sphere_runs
        a, b = robot._self_links
        ia, ib, group_start = robot.self_sphere_pairs
        self.kinematics = robot._chain
        self.fixed = np.asarray(robot.fixed_values, dtype=float)
        self.spheres = (sph.joint.astype(np.int64), np.ascontiguousarray(sph.center), radius)
        self.links = (
            ball_joint.astype(np.int64),
            np.ascontiguousarray(ball_centre),
            ball_radius,
            run_start.astype(np.int64),
            run_size.astype(np.int64),
        )
        self.scene = scene.primitive_arrays
        self.self_pairs = (a, b, ia, ib, group_start)
        self.lower, self.upper = robot.lower.copy(), robot.upper.copy()
        self.speed = robot.motion_radii.max(axis=1)  # (dof,) m per rad of any geometry
        self.link_speed = robot.link_motion_radii  # (dof, links) m per rad of a link's centres
        # (self pairs, dof) m per rad that a joint moves a self pair's links apart: only the
        # joints that move one link and not the other count (as for the meshes' pairs)
        n_links = self.link_speed.shape[1]
        self.pair_speed = np.ascontiguousarray(pair_weights(self.link_speed, a, b, n_links))
        self.start, self.goal = problem.start.copy(), problem.goal.copy()
        self.allow_start = self._allowance(self.start)
        self.allow_goal = self._allowance(self.goal)
        if not allow_ends:
            self.allow_start[:] = self.allow_goal[:] = 0.0

    def sphere_depths(self, q: np.ndarray) -> np.ndarray:
        """Each sphere's smallest signed distance to the scene's objects at q (m)."""
        return _sphere_depths(
            self._q9(np.asarray(q, dtype=float)),
            *self.kinematics,
            *self.spheres,
            *self.links,
            *self.scene,
        )

    def _allowance(self, q: np.ndarray) -> np.ndarray:
        """Per sphere, how deep it is inside an object at q (0 where clear, <= 0)."""
        return np.minimum(self.sphere_depths(q), 0.0) - 1e-9

    def _q9(self, q: np.ndarray) -> np.ndarray:
        return np.concatenate([q, self.fixed])

    def args(self) -> tuple:
        """The compiled checks' arguments: kinematics, spheres, scene and tolerances."""
        return (
            *self.kinematics,
            self.fixed,
            *self.spheres,
            *self.links,
            *self.scene,
            *self.self_pairs,
            self.start,
            self.goal,
            self.allow_start,
            self.allow_goal,
            RELAX,
            self.speed,
            self.link_speed,
            self.pair_speed,
            WORKSPACE_STEP,
        )

    def state_free(self, q: np.ndarray) -> bool:
        """Whether the body spheres at q are clear of the scene and of each other."""
        return bool(_state_free(np.asarray(q, dtype=float), *self.args()))

    def edge_free(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Whether the straight motion qa -> qb is clear, checked at WORKSPACE_STEP."""
        return bool(_edge_free(np.asarray(qa, float), np.asarray(qb, float), *self.args()))

    def clear_prefix(self, chain: np.ndarray) -> np.ndarray:
        """The leading configurations of `chain` (its first is an end) joined by clear
        edges: as far along it as the spheres let a tree grow."""
        n = 1
        while n < len(chain) and self.edge_free(chain[n - 1], chain[n]):
            n += 1
        return chain[:n]


_models: Recent[SphereModel] = Recent()
_chains: Recent[tuple] = Recent()


def end_chains(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """The start's and the goal's retreat chains (`cartesian.retreat_chain`), each solved
    once per robot and configuration (a few milliseconds) and shared by every draw that
    starts or ends there: the problem's, and a plan to a backed-off pose from its start."""
    from .cartesian import retreat_chain

    robot = problem.robot

    def chain(q: np.ndarray) -> np.ndarray:
        key = (id(robot), np.asarray(q, dtype=float).tobytes())
        return _chains.get(key, lambda: (robot, retreat_chain(robot, q)))[1]

    return chain(problem.start), chain(problem.goal)


def sphere_model(problem: Problem, shrink: float = 0.0, allow_ends: bool = True) -> SphereModel:
    """The SphereModel of `problem` with `shrink` and `allow_ends`, built once and shared
    (0.1 ms to build once the robot's arrays are made): the last resorts draw several
    paths on one problem, and each
    found path's corner cuts are judged on the grown spheres (the model holds its problem,
    so the problem's identity stays its own while it is kept)."""
    return _models.get(
        (id(problem), shrink, allow_ends), lambda: SphereModel(problem, shrink, allow_ends)
    )


def sphere_rrt_connect(
    problem: Problem,
    seed: int = 1,
    max_samples: int = MAX_SAMPLES,
    deadline: float | None = None,
    model: SphereModel | None = None,
    halt: np.ndarray | None = None,
    chunk: int = CHUNK,
) -> SpherePath:
    """RRT-Connect from start to goal over the body spheres, then random shortcuts: of
    vertices under `model`, then partial ones (`_cut_corners`) under the covering spheres
    grown by CUT_MARGIN: a relaxed path keeps the narrow ways it found, and no cut takes
    it nearer the meshes than that. Each tree starts as its end's retreat chain
    (`end_chains`: the hand backed off along its approach axis, RETREAT_CHAIN_LENGTH), as
    far as `model` clears its edges.

    Deterministic for a given `seed` (numba's random state is the calling thread's, so a
    draw in another thread finds the same path); `deadline` (time.perf_counter() value)
    may only cut the search short between chunks of `chunk` samples, and `halt` (a
    one-element bool array another thread may set) between two samples. The compiled
    parts release the GIL: a draw in a background thread runs beside the caller's Python
    on another core, taking the GIL back once a chunk."""
    t0 = time.perf_counter()
    model = model or sphere_model(problem)
    dof = problem.robot.dof
    extent = float(np.linalg.norm(model.upper - model.lower))
    args = model.args()
    _seed(seed)
    if not model.state_free(model.start) or not model.state_free(model.goal):
        return SpherePath(False, np.empty((0, dof)), 0, 2, time.perf_counter() - t0, "end blocked")
    if model.edge_free(model.start, model.goal):
        path = np.array([model.start, model.goal])
        return SpherePath(True, path, 0, 2, time.perf_counter() - t0)
    ends = [model.clear_prefix(c) for c in end_chains(problem)]
    n_max = max_samples + 1 + max(len(c) for c in ends)
    trees = np.zeros((2, n_max, dof))
    columns = np.zeros((2, dof, n_max))  # the trees' nodes by joint, for the nearest-node scan
    parents = np.full((2, n_max), -1, dtype=np.int64)
    for side, nodes in enumerate(ends):  # each tree starts as its end's retreat chain
        trees[side, : len(nodes)] = nodes
        columns[side, :, : len(nodes)] = nodes.T
        parents[side, 1 : len(nodes)] = np.arange(len(nodes) - 1)
    sizes = np.array([len(c) for c in ends], dtype=np.int64)
    done, link, turn = 0, np.full(2, -1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    step = RANGE_SHARE * extent
    halt = np.zeros(1, dtype=np.bool_) if halt is None else halt
    while done < max_samples and not halt[0]:
        n = min(chunk, max_samples - done)
        found = _search(
            trees, columns, parents, sizes, link, turn, n, step, model.lower, model.upper, halt,
            *args,
        )  # fmt: skip
        done += n
        late = is_past(deadline)
        if found and not late:
            path = _shortcuts(problem, _join(trees, parents, link), model, halt)
            return SpherePath(True, path, done, int(sizes.sum()), time.perf_counter() - t0)
        if found or late:  # out of time, or a path found too late to be shortcut and used
            break
    why = f"no path in {max_samples} samples"
    if is_past(deadline):
        why = "time limit reached"
    elif done < max_samples:
        why = "halted"
    return SpherePath(
        False, np.empty((0, dof)), done, int(sizes.sum()), time.perf_counter() - t0, why
    )


class SphereDraws:
    """The sphere sampler's draws on one problem, one per (RNG seed, radius shrink (m),
    samples) of `attempts`, in order, each computed once: in the caller's thread when
    first asked for (the next SPHERE_PREFETCH then start ahead), or, from `start()` on,
    all ahead in SPHERE_DRAW_THREADS background threads (the compiled search releases
    the GIL, so it runs beside the optimizer on another core). A draw is the same path
    in any thread (`sphere_rrt_connect`); each stops at `deadline` (a
    time.perf_counter() value; None: none), and `close()` halts them all. The
    multi-start's last resorts and the refinement's new way use it."""

    def __init__(
        self,
        problem: Problem,
        attempts: Sequence[tuple[int, float, int]],
        deadline: float | None = None,
    ):
        self.problem, self.deadline = problem, deadline
        self.attempts = tuple(attempts)
        self._halt = np.zeros(1, dtype=np.bool_)
        self._alarm: threading.Timer | None = None  # sets `_halt` at the deadline
        self._arming = threading.Lock()  # draws in two threads arm it once
        self._found: dict[int, SpherePath] = {}  # drawn in the caller's thread
        self._pool: ThreadPoolExecutor | None = None
        self._ahead: dict[int, Future] = {}  # drawn in the background

    def _draw(self, k: int, chunk: int = CHUNK) -> SpherePath:
        self._arm()
        seed, shrink, samples = self.attempts[k]
        model = sphere_model(self.problem, shrink)
        return sphere_rrt_connect(
            self.problem, seed, samples, self.deadline, model, halt=self._halt, chunk=chunk
        )

    def start(self) -> None:
        """Draw the rest in the background, in order (once; none after `close`)."""
        if self._halt[0]:
            return
        rest = [k for k in range(len(self.attempts)) if k not in self._found]
        for k in rest:
            self._draw_ahead(k)

    def _draw_ahead(self, k: int) -> None:
        """Start draw k in a background thread, unless it is drawn, drawing, or there is
        none (or the draws are closed)."""
        if k >= len(self.attempts) or k in self._found or k in self._ahead or self._halt[0]:
            return
        sphere_model(self.problem, self.attempts[k][1])  # the shared model made here
        if self._pool is None:
            self._pool = ThreadPoolExecutor(SPHERE_DRAW_THREADS, thread_name_prefix="sphere-draws")
        self._ahead[k] = self._pool.submit(self._draw, k, BACKGROUND_CHUNK)

    def __getitem__(self, k: int) -> SpherePath:
        """The k-th draw's SpherePath, waiting for the background thread that draws it
        (at most until the deadline, then halting the draws). The next SPHERE_PREFETCH
        draws start in the background first: while this one is drawn or awaited, the
        caller's core is in compiled code or idle, and the other core is free."""
        for ahead in range(k + 1, k + 1 + SPHERE_PREFETCH):
            self._draw_ahead(ahead)
        if k in self._ahead:
            try:
                return self._ahead[k].result(timeout=seconds_left(self.deadline))
            except (TimeoutError, CancelledError) as stopped:
                self.close()
                why = "time limit reached" if isinstance(stopped, TimeoutError) else "halted"
                dof = self.problem.robot.dof
                return SpherePath(False, np.empty((0, dof)), 0, 0, 0.0, why)
        if k not in self._found:
            self._found[k] = self._draw(k)
        return self._found[k]

    def _arm(self) -> None:
        """Halt the draws at the deadline, once: a search checks the clock only between
        its chunks, the flag at every sample and in its shortcuts, so a draw in any
        thread stops within a sample of the deadline."""
        with self._arming:
            if self._alarm is not None or self.deadline is None or self._halt[0]:
                return
            self._alarm = alarm_at(self.deadline, self._halt)

    def close(self) -> None:
        """Halt the background draws: a running one at its next sample, the rest unstarted."""
        if self._alarm is not None:
            self._alarm.cancel()
        self._halt[0] = True
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)


def shortcut_path(
    problem: Problem,
    path: np.ndarray,
    shrink: float = RELAXED_SHRINK,
    seed: int = 1,
    deadline: float | None = None,
) -> np.ndarray:
    """`path` shortened as the sampler shortens its own, compiled and without mesh queries
    (`_shortcuts`, vertices under the spheres of `shrink`): a seed, certified once refitted.
    Deterministic for a given `seed`; at `deadline` (a time.perf_counter() value) it stops
    with the path as far as shortened."""
    _seed(seed)
    halt = np.zeros(1, dtype=np.bool_)
    alarm = alarm_at(deadline, halt)
    try:
        return _shortcuts(
            problem, np.ascontiguousarray(path, dtype=float), sphere_model(problem, shrink), halt
        )
    finally:
        if alarm is not None:
            alarm.cancel()


def alarm_at(deadline: float | None, halt: np.ndarray) -> threading.Timer | None:
    """A started timer that sets `halt[0]` at `deadline` (None without one): the compiled
    searches and shortcuts read the flag at every sample, not the clock."""
    if deadline is None:
        return None
    alarm = threading.Timer(seconds_left(deadline), halt.fill, (True,))
    alarm.daemon = True
    alarm.start()
    return alarm


def _shortcuts(
    problem: Problem, path: np.ndarray, model: SphereModel, halt: np.ndarray
) -> np.ndarray:
    """Vertices dropped where `model` clears the straight edge that replaces them, then
    corners cut where the covering spheres grown by CUT_MARGIN clear the cut (numba's
    random state as it is); both stop, the path as far as shortened, once `halt[0]` is set."""
    path = _shortcut(path, SHORTCUTS, halt, *model.args())
    return _cut_corners(path, CORNER_CUTS, halt, *sphere_model(problem, -CUT_MARGIN).args())


def _join(trees: np.ndarray, parents: np.ndarray, link: np.ndarray) -> np.ndarray:
    """The path start -> goal through the nodes link[0] of the start tree and link[1] of
    the goal tree, which the search connected."""
    out = []
    for side in (0, 1):
        k, branch = int(link[side]), []
        while k >= 0:
            branch.append(trees[side, k])
            k = int(parents[side, k])
        out.append(branch[::-1] if side == 0 else branch)
    return np.array(out[0] + out[1][1:])  # the joined nodes are the same configuration


@njit(cache=True)
def _seed(seed):
    np.random.seed(seed)  # noqa: NPY002 (numba compiles only the legacy generator)


@njit(cache=True)
def _sphere_depths(
    q9, iq, parent, R0, p0, kind, axis, sj, sc, sr, bj, bc, br, rs, rn, R, tl, h, code
):
    """Each sphere's smallest signed distance to the scene's objects at q9."""
    Rj, pj = chain.placements(q9.reshape(1, -1), iq, parent, R0, p0, kind, axis)
    C = chain.points(Rj, pj, sj, sc)[0]
    out = np.full(sr.size, np.inf)
    for m in range(sr.size):
        for o in range(R.shape[0]):
            px, py, pz = sdf._local(C, m, R, tl, o)
            q0, q1, q2 = sdf._face_gaps(px, py, pz, h, o, code[o])
            out[m] = min(out[m], sdf._signed(q0, q1, q2) - sr[m])
    return out


@njit(cache=True)
def _work(*args):
    """Scratch for one state check, sized from `SphereModel.args`: full configuration,
    joint placements, sphere and link-ball centres, which links' sphere centres are
    computed, and the clearance of each link to the scene and of each self link pair."""
    iq, fixed, sr, br, la, qs = args[0], args[6], args[9], args[12], args[19], args[24]
    nj = iq.size
    return (
        np.empty(qs.size + fixed.size),
        np.empty((nj, 3, 3)),
        np.empty((nj, 3)),
        np.empty((sr.size, 3)),
        np.empty((br.size, 3)),
        np.zeros(br.size, dtype=np.bool_),
        np.empty(br.size),
        np.empty(la.size),
    )


@njit(cache=True, nogil=True)
def _state_free(q, *args):
    return _free(q, _work(*args), *args)


@njit(cache=True)
def _free(q, work, *args):
    """Whether the body spheres at q are clear of the scene and of each other: `_edge`
    of the one state."""
    return _edge(q, q, work, *args)


# a squared distance beyond this factor of a squared reach is beyond the reach after any
# rounding of the root and the subtractions (relative errors near 1e-16): the pair is
# decided, or shown not to be the nearest, without its root, as it would be with it
_SURELY = 1.0 + 1e-12


@njit(cache=True, inline="always")
def _centres(Rj, pj, sj, sc, start, count, C, have, k):
    if not have[k]:
        for m in range(start, start + count):
            chain.point(Rj, pj, sj[m], sc, m, C, m)
        have[k] = True


@njit(cache=True, nogil=True)
def _edge_free(qa, qb, *args):
    return _edge(qa, qb, _work(*args), *args)


@njit(cache=True)
def _edge(
    qa, qb, work, iq, parent, R0, p0, kind, axis, fixed, sj, sc, sr, bj, bc, br, rs, rn, R,
    tl, h, code, la, lb, ia, ib, gs, qs, qg, allow_s, allow_g, relax, speed, lspeed, pspeed,
    wstep,
):  # fmt: skip
    """Every state from qa (excluded) to qb (included), no sphere centre moving more than
    `wstep` between two of them, is free; coarse states first (bit-reversed order). A
    checked state's clearances also clear the states within them, which are then skipped
    (conservative advancement: in open space a few checks cover an edge): each link's gap
    to the scene against how far that link's sphere centres move per state, each self link
    pair's against how far the joints between its links move them apart
    (`certificate.pair_weights`: a joint that moves both links moves them as one).

    A state is blocked where a sphere is inside an object (beyond what it is allowed near
    an end) or two spheres of a self pair overlap. Its clearances (m, >= 0): each link's
    least gap to an object, each self link pair's least gap. Sphere centres are placed only
    for links whose ball reaches an object's box or another link's ball; the others' gaps
    are bounded by their balls. The state check is this loop's body, not a call: a compiled
    call passes its three dozen arrays with a reference count each (about 1 us a call,
    measured), as much as the check itself."""
    q9, Rj, pj, C, L, have, link_gap, pair_gap = work
    dof = qa.size
    reach = 0.0  # m: the most any sphere centre moves over the whole edge
    for j in range(dof):
        reach += abs(qb[j] - qa[j]) * speed[j]
    n = max(1, int(math.ceil(reach / wstep)))
    move = np.zeros(lspeed.shape[1])  # m per state, of each link's sphere centres
    for k in range(move.size):
        for j in range(dof):
            move[k] += abs(qb[j] - qa[j]) * lspeed[j, k]
        move[k] /= n
    apart = np.zeros(pspeed.shape[0])  # m per state, of each self link pair
    for g in range(apart.size):
        for j in range(dof):
            apart[g] += abs(qb[j] - qa[j]) * pspeed[g, j]
        apart[g] /= n
    levels = 0
    while (1 << levels) < n:
        levels += 1
    q = np.empty(dof)
    cleared = np.zeros(n + 1, dtype=np.bool_)
    for step in range(1 << levels):
        i = 0
        for b in range(levels):  # bit reversal of step: n, n/2, n/4 ... first
            if step & (1 << b):
                i |= 1 << (levels - 1 - b)
        i = (1 << levels) - i
        if i > n or cleared[i]:
            continue
        s = i / n
        for j in range(dof):
            q[j] = qa[j] + s * (qb[j] - qa[j])
        # the state check
        q9[:dof] = q
        q9[dof:] = fixed
        chain.place(q9, iq, parent, R0, p0, kind, axis, Rj, pj)
        for k in range(br.size):
            chain.point(Rj, pj, bj[k], bc, k, L, k)
            have[k] = False
        ds, dg = 0.0, 0.0
        for j in range(dof):
            ds = max(ds, abs(q[j] - qs[j]))
            dg = max(dg, abs(q[j] - qg[j]))
        ws, wg = max(0.0, 1.0 - ds / relax), max(0.0, 1.0 - dg / relax)
        for k in range(br.size):
            link_gap[k] = np.inf
            near = br[k] * br[k] * _SURELY  # squared distances past it: the ball clears the box
            far = np.inf  # the least squared distance to a box the ball surely clears
            for o in range(R.shape[0]):
                d2 = sdf._box_distance2(L, k, R, tl, h, o)
                if d2 > near:
                    far = min(far, d2)
                    continue
                ball = math.sqrt(d2) - br[k]
                if ball > 0.0:
                    link_gap[k] = min(link_gap[k], ball)
                    continue
                _centres(Rj, pj, sj, sc, rs[k], rn[k], C, have, k)
                for m in range(rs[k], rs[k] + rn[k]):
                    px, py, pz = sdf._local(C, m, R, tl, o)
                    q0, q1, q2 = sdf._face_gaps(px, py, pz, h, o, code[o])
                    d = sdf._signed(q0, q1, q2) - sr[m]
                    if d < min(ws * allow_s[m], wg * allow_g[m]):
                        return False
                    link_gap[k] = min(link_gap[k], d)
            if far < np.inf:  # the root taken once: it and the subtraction keep the order
                link_gap[k] = min(link_gap[k], math.sqrt(far) - br[k])
            link_gap[k] = max(link_gap[k], 0.0)
        for g in range(la.size):
            ka, kb = la[g], lb[g]
            dx, dy, dz = L[ka, 0] - L[kb, 0], L[ka, 1] - L[kb, 1], L[ka, 2] - L[kb, 2]
            ball = math.sqrt(dx * dx + dy * dy + dz * dz) - br[ka] - br[kb]
            pair_gap[g] = ball if ball > 0.0 else np.inf
            if ball > 0.0:
                continue
            _centres(Rj, pj, sj, sc, rs[ka], rn[ka], C, have, ka)
            _centres(Rj, pj, sj, sc, rs[kb], rn[kb], C, have, kb)
            stop = gs[g + 1] if g + 1 < gs.size else ia.size
            for e in range(gs[g], stop):
                u, v = ia[e], ib[e]
                dx, dy, dz = C[u, 0] - C[v, 0], C[u, 1] - C[v, 1], C[u, 2] - C[v, 2]
                d2 = dx * dx + dy * dy + dz * dz
                within = sr[u] + sr[v] + pair_gap[g]
                if d2 > within * within * _SURELY:  # farther apart than the least gap so far
                    continue
                d = math.sqrt(d2) - sr[u] - sr[v]
                if d < 0.0:
                    return False
                pair_gap[g] = min(pair_gap[g], d)
        room = float(n)  # states on either side that stay free, at most
        for k in range(move.size):
            if move[k] > 0.0:
                room = min(room, link_gap[k] / move[k])
        for g in range(apart.size):
            if apart[g] > 0.0:
                room = min(room, pair_gap[g] / apart[g])
        span = int(room)
        cleared[max(1, i - span) : min(n, i + span) + 1] = True
    return True


@njit(cache=True)
def _nearest(columns, size, q, dist):
    """The first of the nodes 0 .. size - 1 nearest q (Euclidean), from the nodes by joint
    (dof, n): each joint's squared gaps are added to all nodes' sums at once, contiguous,
    which the compiler vectorizes (in the same order per node as a node-by-node sum, so
    the same node)."""
    d = dist[:size]
    d[:] = 0.0
    for j in range(q.size):
        row, qj = columns[j], q[j]
        for k in range(size):
            d[k] += (row[k] - qj) ** 2
    best, arg = np.inf, 0
    for k in range(size):
        if d[k] < best:
            best, arg = d[k], k
    return arg


@njit(cache=True, inline="always")
def _extend(tree, columns, parents, sizes, side, target, step, dist, near, work, args):
    """Grow tree `side` from its nearest node towards target by at most `step` (from node
    `near` where the caller knows it to be the nearest; -1: scan for it): the new node's
    index, or -1 when the edge is blocked; `reached` when it is the target. Inlined in
    `_search`, its one caller, with the model's arrays as one tuple `args`: a compiled
    call would pass each of them with a reference count."""
    size = sizes[side]
    if near < 0:
        near = _nearest(columns[side], size, target, dist)
    q0 = tree[side, near]
    gap = math.sqrt(((target - q0) ** 2).sum())
    reached = gap <= step
    q = target.copy() if reached else q0 + (target - q0) * (step / gap)
    if size >= tree.shape[1] or not _edge(q0, q, work, *args):
        return -1, False
    tree[side, size] = q
    columns[side, :, size] = q
    parents[side, size] = near
    sizes[side] = size + 1
    return size, reached


@njit(cache=True, nogil=True)
def _search(trees, columns, parents, sizes, link, turn, samples, step, lower, upper, halt, *args):
    """`samples` iterations of RRT-Connect: extend one tree towards a uniform sample, then
    the other greedily towards the new node; the trees swap roles each iteration (`turn`
    holds whose it is). True once they connect, link[0] and link[1] the joined nodes of
    the start and goal tree; False also once `halt[0]` is set (checked every sample,
    counted as done)."""
    dof = lower.size
    work = _work(*args)
    dist = np.empty(trees.shape[1])
    for _ in range(samples):
        if halt[0]:
            return False
        a = turn[0]
        b = 1 - a
        turn[0] = b
        target = lower + np.random.random(dof) * (upper - lower)  # noqa: NPY002
        new, _ = _extend(trees, columns, parents, sizes, a, target, step, dist, -1, work, args)
        if new < 0:
            continue
        q = trees[a, new].copy()
        other = -1
        while True:
            # after a step towards q, the new node is the nearest to q: every other node is
            # at least as far as the one it was grown from, which was `step` farther
            other, reached = _extend(trees, columns, parents, sizes, b, q, step, dist, other,
                                     work, args)  # fmt: skip
            if other < 0:
                break
            if reached:
                link[a], link[b] = new, other
                return True
    return False


@njit(cache=True, nogil=True)
def _shortcut(path, attempts, halt, *args):
    """Drop the vertices between two whose straight edge is free: greedily from the start
    (each vertex to the farthest it sees), then `attempts` random pairs. An edge found
    blocked stays blocked (its two vertices are the same configurations wherever they
    move in the array), so it is not checked again: on a path shortened to a few
    vertices, most random pairs are ones already tried."""
    pts = path.copy()
    n = pts.shape[0]
    ids = np.arange(n)  # each vertex's index in `path`
    blocked = np.zeros((n, n), dtype=np.bool_)
    work = _work(*args)
    i = 0
    while i < n - 2 and not halt[0]:
        for j in range(n - 1, i + 1, -1):
            if _edge_once(pts, ids, blocked, i, j, work, *args):
                gap = j - i - 1
                pts[i + 1 : n - gap] = pts[j:n].copy()
                ids[i + 1 : n - gap] = ids[j:n].copy()
                n -= gap
                break
        i += 1
    for _ in range(attempts):
        if n <= 2 or halt[0]:
            break
        i, j = np.random.randint(0, n), np.random.randint(0, n)  # noqa: NPY002
        if i > j:
            i, j = j, i
        if j - i < 2:
            continue
        if _edge_once(pts, ids, blocked, i, j, work, *args):
            gap = j - i - 1
            pts[i + 1 : n - gap] = pts[j:n].copy()
            ids[i + 1 : n - gap] = ids[j:n].copy()
            n -= gap
    return pts[:n].copy()


@njit(cache=True)
def _edge_once(pts, ids, blocked, i, j, work, *args):
    """`_edge` from vertex i to vertex j, unless that edge was found blocked before."""
    a, b = ids[i], ids[j]
    if blocked[a, b]:
        return False
    if _edge(pts[i], pts[j], work, *args):
        return True
    blocked[a, b] = True
    return False


@njit(cache=True)
def _along(pts, length, k, s):
    """The point at arc length s of the path's segment k (cumulative lengths `length`)."""
    return pts[k] + (s - length[k]) / max(length[k + 1] - length[k], 1e-300) * (pts[k + 1] - pts[k])


@njit(cache=True, nogil=True)
def _cut_corners(path, attempts, halt, *args):
    """OMPL's partial shortcuts: two points drawn uniformly by arc length, on different
    segments, are joined straight where that edge is free, and the path between them is
    dropped. Vertex shortcuts leave the sampler's corners at its nodes; these cut them, so
    the path the kernel refits is nearer the shortest in its passage."""
    work = _work(*args)
    cap = path.shape[0] + attempts  # a cut adds at most one vertex
    pts = np.empty((cap, path.shape[1]))
    n = path.shape[0]
    pts[:n] = path
    length = np.zeros(cap)
    for _ in range(attempts):
        if n <= 2 or halt[0]:
            break
        for k in range(1, n):
            length[k] = length[k - 1] + math.sqrt(((pts[k] - pts[k - 1]) ** 2).sum())
        if length[n - 1] <= 0.0:
            break
        s1, s2 = np.random.random() * length[n - 1], np.random.random() * length[n - 1]  # noqa: NPY002
        if s1 > s2:
            s1, s2 = s2, s1
        i = min(max(np.searchsorted(length[:n], s1, side="right") - 1, 0), n - 2)
        j = min(max(np.searchsorted(length[:n], s2, side="right") - 1, 0), n - 2)
        if i == j:
            continue
        a, b = _along(pts, length, i, s1), _along(pts, length, j, s2)
        if not (_free(a, work, *args) and _edge(a, b, work, *args)):
            continue
        tail = pts[j + 1 : n].copy()
        pts[i + 1] = a
        pts[i + 2] = b
        pts[i + 3 : i + 3 + tail.shape[0]] = tail
        n = i + 3 + tail.shape[0]
    return pts[:n].copy()
