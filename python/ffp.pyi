"""ffp: the feasible force polytope (FFP) of a legged robot's foot.

The forces f (N, world frame) the manipulating foot can apply to the
environment while the robot stands on its other feet, without exceeding a
joint torque limit and without a stance foot slipping: {f : A f <= b}.
Conventions: the repository's docs/ffp-model.md; case files:
docs/case-format.md.
"""

from os import PathLike
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike]
_Vec3 = Union[Sequence[float], npt.NDArray[np.float64]]

class FfpError(ValueError):
    """An input ffp refuses or a result it cannot trust; the message names
    the file, field and value, as the command line prints it."""

class Solution:
    """The FFP of one configuration."""

    @property
    def status(self) -> str:
        """"ok" (full-dimensional), "empty" or "degenerate" (flat)."""
    @property
    def A(self) -> npt.NDArray[np.float64]:
        """Facet normals, unit, world frame: (n, 3)."""
    @property
    def b(self) -> npt.NDArray[np.float64]:
        """Facet offsets (N): (n,)."""
    @property
    def equalities(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """A flat FFP's affine hull: (normals (k, 3), offsets (k,))."""
    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """Vertices (N): (m, 3)."""
    @property
    def dim(self) -> int:
        """3, less when flat, -1 when empty."""
    @property
    def mass(self) -> float:
        """Total mass of the robot (kg)."""
    @property
    def com(self) -> npt.NDArray[np.float64]:
        """Centre of mass, world (m)."""
    @property
    def min_force(self) -> Optional[tuple[float, npt.NDArray[np.float64]]]:
        """The smallest infeasible force: (value in N, unit direction)."""
    @property
    def zero_inside(self) -> bool:
        """Whether f = 0 is feasible."""
    def ray_max(self, u: _Vec3) -> Optional[float]:
        """max {t >= 0 : t u in FFP} for a direction u; None if the ray misses."""
    def margin(self, f: _Vec3) -> float:
        """min_k (b_k - a_k . f) (N); negative outside, -inf when empty."""
    def contains(self, f: _Vec3, tol: float = 1e-9) -> bool:
        """Whether margin(f) >= -tol."""
    @property
    def reason(self) -> Optional[str]:
        """Why it is empty; None when it is not."""
    @property
    def certificate(self) -> Optional[dict[str, Any]]:
        """An empty FFP's certificate: {"violation": N, "rows": [{"leg", "role",
        "kind", "joint" | "face" | "index", "weight"}]}, the constraints that
        cannot hold together; None when not empty."""
    def to_dict(self) -> dict[str, Any]:
        """The `expected.ffp` object of docs/case-format.md (with reason and
        certificate when empty)."""

class Model:
    """A robot's model numbers at one configuration (`ffp model`)."""

    @property
    def mass(self) -> float:
        """Total mass (kg)."""
    def to_dict(self) -> dict[str, Any]:
        """The `expected.model` object of docs/case-format.md."""

class Configuration:
    """One checked configuration of a robot."""

    @staticmethod
    def load(path: _Path) -> "Configuration":
        """The configuration of a case file."""
    def solve(self, method: str = "lifted") -> Solution:
        """Its FFP: method "lifted" (default), "lifted-dd" or "per-leg"."""
    def limits(self, a: _Vec3) -> dict[str, Any]:
        """What caps the force along a: {"support": N, "rows": [...]}, the
        support LP's binding constraints (ffp solve --limits)."""
    def model(self) -> Model:
        """Its model numbers."""
    def dynamics(self) -> dict[str, Any]:
        """Its rigid-body dynamics at its velocities: the `expected.dynamics`
        object (coordinates, M, h, gravity_forces, contacts,
        manip_foot_frame_jacobian)."""
    @property
    def warnings(self) -> list[str]:
        """What the checks warned about (massless links, ...)."""
    @property
    def joint_angles(self) -> dict[str, float]:
        """Joint angles by joint (rad)."""

class Robot:
    """A robot from its URDF."""

    @staticmethod
    def from_urdf(
        path: _Path, legs: Optional[Union[dict[str, str], Sequence[tuple[str, str]]]] = None
    ) -> "Robot":
        """Load a URDF; legs: {leg name: foot link} in order (or pairs), default ANYmal's."""
    @property
    def legs(self) -> list[str]:
        """Leg names, model order."""
    @property
    def joints(self) -> list[str]:
        """Joint names, model order."""
    @property
    def mass(self) -> float:
        """Total mass (kg)."""
    def configure(self, **fields: Any) -> Configuration:
        """A configuration from a case file's `input` fields as keyword
        arguments (base_position, base_quat_xyzw, joint_angles, manip_leg,
        stance_legs, mu, pyramid_faces, and the optional ones), checked as a
        case file is."""
    def solve(self, method: str = "lifted", **fields: Any) -> Solution:
        """configure(**fields).solve(method)."""

class Table:
    """A look-up table of FFPs over a grid of configurations (`ffp sweep`)."""

    def __init__(self, path: _Path) -> None:
        """Load and check a table file."""
    @property
    def axes(self) -> list[tuple[str, float, float, int]]:
        """The grid's axes: (name, lo, hi, count)."""
    @property
    def n_cells(self) -> int:
        """Number of cells."""
    @property
    def robot(self) -> str:
        """The robot the table was swept for."""
    def margin(self, key: Sequence[float], f: _Vec3) -> dict[str, Any]:
        """Margin (N) at the nearest cell: {"value", "cell", "clamped"}."""
    def margin_simplex(self, key: Sequence[float], f: _Vec3) -> dict[str, Any]:
        """The conservative margin between grid points, as margin()."""
    def margin_blend(self, key: Sequence[float], f: _Vec3) -> dict[str, Any]:
        """An estimate between grid points (not a bound), as margin()."""
    def margin_bounded(self, key: Sequence[float], f: _Vec3) -> dict[str, Any]:
        """The blend less its box's calibrated bound, as margin(): a lower
        bound when >= 0 (as far as the calibration measured), an estimate of
        how far outside when negative; FfpError (NoBound) where the box has
        no bound."""
    def contains(self, key: Sequence[float], f: _Vec3, shrink: float = 1.0) -> bool:
        """Whether f lies in shrink * FFP of the nearest cell."""
    def max_force_along(self, key: Sequence[float], u: _Vec3) -> Optional[float]:
        """Largest force (N) along u at the nearest cell."""
    def cell(self, index: int) -> dict[str, Any]:
        """Cell index: {"status", "A" (n, 3), "b"}."""

class Bound:
    """The haptic bound (the paper's Sec. III): per device cycle, the
    joystick position in, the device force and the foot offset out."""

    def __init__(self, **settings: Any) -> None:
        """Settings as keywords (default the paper's): stiffness (N/m, one
        or three), scaling, shrink, wall_margin, wall_stiffness,
        wall_damping, force_limit, dead_band, feedback_gain,
        centering_stiffness, centering_damping, com_margin, device_to_world."""
    def update(
        self,
        position: _Vec3,
        velocity: _Vec3,
        gripper: bool = False,
        A: Optional[npt.ArrayLike] = None,
        b: Optional[Sequence[float]] = None,
        table: Optional[Table] = None,
        key: Optional[Sequence[float]] = None,
        interpolate: bool = False,
        foot_error: Optional[_Vec3] = None,
        com: Optional[Sequence[float]] = None,
        com_map: Optional[Sequence[Sequence[float]]] = None,
        feet: Optional[Sequence[Sequence[float]]] = None,
    ) -> dict[str, Any]:
        """One cycle with the force bound from A, b or from table at key:
        {"status", "device_force", "foot_offset", "active_facets", "near",
        "outside", "extrapolated", "origin_outside", "force_margin"}."""

def solve_case(path: _Path, method: str = "lifted") -> Solution:
    """Solve the FFP of a case file (`ffp solve`)."""

def model_case(path: _Path) -> Model:
    """The model numbers of a case file (`ffp model`)."""

def dynamics_case(path: _Path) -> dict[str, Any]:
    """The rigid-body dynamics of a case file (`ffp dynamics`)."""

def solve_many(
    configs: list[Configuration], method: str = "lifted", threads: Optional[int] = None
) -> list[Solution]:
    """Solve many configurations in parallel, without the GIL."""

def sweep(
    spec: _Path, out: _Path, progress: Optional[Callable[[int, int], Any]] = None
) -> int:
    """Sweep a spec into a table file (`ffp sweep SPEC -o OUT`); returns the cell count."""
