"""Plan a problem and watch it: the Panda, the scene and the motion in meshcat.

    python scripts/plan_and_visualize.py [--scene S.yaml] [--request R.yaml]
        [--html plan.html] [--plots plan.png] [--no-show] [--seconds N]
        [--no-seed] [--overlay LABEL:COLOUR:TRAJ.json ...]

The command line lives in `rkhs_planner.visualize.command` (`--help` lists every flag).
"""

import sys

from rkhs_planner.visualize.command import main

if __name__ == "__main__":
    sys.exit(main())
