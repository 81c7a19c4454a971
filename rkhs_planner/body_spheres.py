"""Body spheres: the spheres that cover a robot's collision meshes, read from robots/."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from .errors import PlanningInputError

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
DEFAULT_SPHERES = ROBOTS_DIR / "panda_spheres.yaml"
# the Panda links whose meshes the body spheres cover (every link with collision geometry)
PANDA_SPHERE_LINKS = (
    "panda_link0",
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
)


@dataclass(frozen=True)
class BodySpheres:
    """Spheres attached to pinocchio joints: centres in the joint frame, radii, link names."""

    joint: np.ndarray  # (M,) parent joint index in the pinocchio model
    center: np.ndarray  # (M, 3) centre in the parent joint frame
    radius: np.ndarray  # (M,)
    link: tuple[str, ...]  # (M,) link (body frame) name
    # m: every sampled surface point lies at least this far inside a sphere of its link (the
    # radii include it), and every surface point is closer than this to a sample, so the
    # spheres cover the whole surface; the checks subtract it once more from sphere
    # distances, as a safety margin
    padding: float = 0.0

    def __len__(self) -> int:
        return len(self.radius)


def load_spheres(model: pin.Model, path: Path = DEFAULT_SPHERES) -> BodySpheres:
    """Read the sphere file (centres in each link's frame) and express them in joint frames."""
    try:
        spec = yaml.safe_load(Path(path).read_text())
        links = spec["links"]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise PlanningInputError(f"cannot read body spheres from {path}: {exc}") from exc
    joint, center, radius, names = [], [], [], []
    for link, spheres in links.items():
        if not model.existFrame(link):
            raise PlanningInputError(f"sphere file names unknown link {link!r}")
        frame = model.frames[model.getFrameId(link)]
        for x, y, z, r in spheres:
            joint.append(frame.parentJoint)
            center.append(frame.placement.act(np.array([x, y, z], dtype=float)))
            radius.append(float(r))
            names.append(link)
    return BodySpheres(
        np.asarray(joint, dtype=int),
        np.asarray(center),
        np.asarray(radius),
        tuple(names),
        float(spec.get("padding", 0.0)),
    )
