"""Meshes and poses for the drawing: tubes along polylines, spheres, a picture plane, and
homogeneous transforms."""

from __future__ import annotations

import numpy as np

from .meshcat_imports import mg


def tube_mesh(points: np.ndarray, radius: float, sides: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a closed tube of the given radius along a polyline."""
    P = np.asarray(points, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-9])
    P = P[keep]
    if len(P) < 2:
        return sphere_mesh(P[:1], radius)
    tangent = np.gradient(P, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    # Parallel-transport a normal along the curve so the tube does not twist.
    ref = np.array([0.0, 0.0, 1.0]) if abs(tangent[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal = np.empty_like(P)
    n = np.cross(tangent[0], ref)
    for k, tk in enumerate(tangent):
        n = n - tk * (n @ tk)
        norm = np.linalg.norm(n)
        n = n / norm if norm > 1e-9 else np.cross(tk, ref) / np.linalg.norm(np.cross(tk, ref))
        normal[k] = n
    binormal = np.cross(tangent, normal)
    angle = 2 * np.pi * np.arange(sides) / sides
    ring = (
        np.cos(angle)[None, :, None] * normal[:, None]
        + np.sin(angle)[None, :, None] * binormal[:, None]
    )
    V = (P[:, None] + radius * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(P) - 1), np.arange(sides), indexing="ij")
    a = i * sides + j
    b = i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    F = np.concatenate([np.stack([a, c, b], -1), np.stack([b, c, d], -1)]).reshape(-1, 3)
    # Caps: a centre vertex at each end.
    first, last = len(V), len(V) + 1
    V = np.vstack([V, P[0], P[-1]])
    j = np.arange(sides)
    cap0 = np.stack([np.full(sides, first), (j + 1) % sides, j], -1)
    end = (len(P) - 1) * sides
    cap1 = np.stack([np.full(sides, last), end + j, end + (j + 1) % sides], -1)
    return V, np.vstack([F, cap0, cap1])


def sphere_mesh(
    centers: np.ndarray, radius: float, rings: int = 8, segments: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """One triangle mesh holding a UV sphere at each centre (so a single meshcat object)."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = 2 * np.pi * np.arange(segments) / segments
    body = np.stack(
        [
            np.outer(np.sin(theta), np.cos(phi)).ravel(),
            np.outer(np.sin(theta), np.sin(phi)).ravel(),
            np.repeat(np.cos(theta), segments),
        ],
        -1,
    )
    unit = np.vstack([[0.0, 0.0, 1.0], body, [0.0, 0.0, -1.0]])
    top, bottom = 0, len(unit) - 1
    faces = []
    j = np.arange(segments)
    jn = (j + 1) % segments
    faces.append(np.stack([np.full(segments, top), 1 + j, 1 + jn], -1))
    for r in range(rings - 2):
        a, b = 1 + r * segments + j, 1 + r * segments + jn
        c, d = a + segments, b + segments
        faces += [np.stack([a, c, b], -1), np.stack([b, c, d], -1)]
    last = 1 + (rings - 2) * segments
    faces.append(np.stack([np.full(segments, bottom), last + jn, last + j], -1))
    unit_faces = np.vstack(faces)
    C = np.atleast_2d(np.asarray(centers, dtype=float))
    V = (C[:, None] + radius * unit[None]).reshape(-1, 3)
    F = (unit_faces[None] + len(unit) * np.arange(len(C))[:, None, None]).reshape(-1, 3)
    return V, F


class PlaneGeometry(mg.Geometry):
    """three.js PlaneGeometry (in the local xy plane, facing +z): meshcat 0.3.2 lacks one."""

    def __init__(self, width: float, height: float):
        super().__init__()
        self.width, self.height = width, height

    def lower(self, object_data):
        """The geometry as three.js's JSON, as meshcat sends it."""
        return {
            "uuid": self.uuid,
            "type": "PlaneGeometry",
            "width": self.width,
            "height": self.height,
            "widthSegments": 1,
            "heightSegments": 1,
        }


def homogeneous(R: np.ndarray | None = None, p: np.ndarray | None = None) -> np.ndarray:
    """The 4x4 transform of a rotation R and a translation p (identity where omitted)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def facing(direction: np.ndarray) -> np.ndarray:
    """Rotation whose local +z points along `direction` and local +y is as close to world up."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0])
    x = np.cross(up, z)
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-9 else np.array([1.0, 0.0, 0.0])
    return np.column_stack([x, np.cross(z, x), z])
