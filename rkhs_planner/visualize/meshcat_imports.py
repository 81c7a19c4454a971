"""meshcat and pinocchio's meshcat visualizer, imported once with their start-up warning
silenced (meshcat's server module imports a deprecated zmq module)."""

import warnings

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from meshcat.servers.tree import SceneTree, find_node, walk
    from pinocchio.visualize import MeshcatVisualizer

__all__ = ["Animation", "MeshcatVisualizer", "SceneTree", "find_node", "meshcat", "mg", "walk"]
