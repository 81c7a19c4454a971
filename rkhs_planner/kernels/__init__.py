"""Kernels on time: scalar kernels k(s, t) and matrix-valued kernels K(s, t) = sum_m k_m(s, t) B_m.

Scalar kernels follow scikit-learn's habit: one small object, evaluated on arrays in one
call, `k(S, T)` -> Gram matrix (len(S), len(T)) and `k(S)` -> the Gram matrix of S with
itself, `k.diag(S)` its diagonal, composed with `+` and `*` (a number c >= 0 stands for
the constant kernel c), with time derivatives on either argument. `scalar` holds the
interface and the composites, `radial` the Gaussian and Laplacian, `basis` the B-spline
and waypoint kernels, `matrix` the matrix-valued kernels.
"""

from .basis import CubicBSpline, WaypointMetric
from .matrix import MatrixKernel, correlation
from .radial import VECTOR_APPLY, GaussianRBF, LaplacianRBF
from .scalar import ConstantKernel, Derivative, Kernel, Product, Stationary, Sum

__all__ = [
    "VECTOR_APPLY",
    "ConstantKernel",
    "CubicBSpline",
    "Derivative",
    "GaussianRBF",
    "Kernel",
    "LaplacianRBF",
    "MatrixKernel",
    "Product",
    "Stationary",
    "Sum",
    "WaypointMetric",
    "correlation",
]
