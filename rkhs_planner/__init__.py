"""rkhs-planner: functional gradient motion planning in reproducing kernel Hilbert spaces."""
