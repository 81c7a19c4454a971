"""Reproduce the experiments of "Functional Gradient Motion Planning in Reproducing Kernel
Hilbert Spaces" and set our figures beside the paper's.

    python scripts/reproduce_paper.py [--experiment NAME] [--quick] [--out DIR] [--seed N]

The experiments live in `rkhs_planner.experiments` (its docstring describes each); this
script parses the arguments and runs them. The defaults write the committed docs/paper/,
which tests/test_paper_numbers.py reruns and compares.
"""

from __future__ import annotations

import os

# The matrices here are small: BLAS threads only contend with the worker processes.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

from rkhs_planner.experiments import EXPERIMENTS, Scale, reproduce  # noqa: E402

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "docs" / "paper"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--experiment", choices=EXPERIMENTS, action="append", help="only this one (repeatable)"
    )
    parser.add_argument("--quick", action="store_true", help="a reduced form (a minute or two)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    parser.add_argument("--seed", type=int, default=0, help="first random scene seed")
    parser.add_argument("--scenes", type=int, help="number of random scenes")
    parser.add_argument(
        "--workers", type=int, help="processes for the sweeps (default 2; same numbers)"
    )
    args = parser.parse_args(argv)
    scale = Scale.quick() if args.quick else Scale()
    if args.scenes is not None:
        scale = replace(scale, n_scenes=args.scenes)
    if args.workers is not None:
        scale = replace(scale, workers=args.workers)
    command = "python scripts/reproduce_paper.py"
    command += "".join(f" --experiment {n}" for n in args.experiment or ())
    command += " --quick" * args.quick + f" --seed {args.seed}"
    command += f" --scenes {args.scenes}" if args.scenes is not None else ""
    reproduce(args.experiment or EXPERIMENTS, args.out, scale, args.seed, command)
    return 0


if __name__ == "__main__":
    sys.exit(main())
