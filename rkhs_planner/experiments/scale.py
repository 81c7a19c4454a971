"""How big each experiment is: the committed full form, --quick, and the tests' tiny form."""

from __future__ import annotations

from dataclasses import dataclass

STEP_SWEEP = (2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0)


@dataclass(frozen=True)
class Scale:
    """Scene counts, iteration counts and worker processes of one reproduction. The
    numbers do not depend on `workers`: every task builds its own problem."""

    n_scenes: int = 100
    kernel_iterations: int = 10
    n_max_points: int = 4
    large_iterations: int = 5  # "after 5 large steps"
    quadrature_iterations: int = 10
    countertop_iterations: tuple[int, ...] = (10, 25)
    maze_max_iterations: int = 200
    step_sweep: tuple[float, ...] = STEP_SWEEP
    workers: int = 2

    @classmethod
    def quick(cls) -> Scale:
        """A reduced form (a minute or two): 16 scenes, a coarser step sweep."""
        return cls(n_scenes=16, step_sweep=(2.0, 4.0, 8.0, 16.0, 32.0, 64.0))

    @classmethod
    def tiny(cls) -> Scale:
        """Seconds per experiment, for the tests: 3 scenes, a few iterations, one process."""
        return cls(
            n_scenes=3,
            kernel_iterations=3,
            large_iterations=2,
            quadrature_iterations=2,
            countertop_iterations=(2, 4),
            maze_max_iterations=30,
            step_sweep=(8.0, 32.0),
            workers=1,
        )
