"""MotionBenchMaker sweep: rkhs, chomp and RRT-Connect side by side in one run.

    python scripts/bench_mbm.py scenes/mbm_panda --workers 2 --out docs/mbm

The command line lives in `rkhs_planner.sweep` (`--help` lists its options).
"""

import sys

from rkhs_planner.sweep import main

if __name__ == "__main__":
    sys.exit(main())
