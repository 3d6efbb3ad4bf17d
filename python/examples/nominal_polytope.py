"""Solve the bundled ANYmal B's nominal stance (LF foot lifted) and draw its
feasible force polytope as the paper's Fig. 8: the forces the foot can apply
to the environment, in newtons, world frame.

    pip install ./python matplotlib
    python python/examples/nominal_polytope.py [out.png]

The arrays are what pycapacity-style tools return for a force polytope: the
vertices (m, 3), the half-space form A f <= b, and the faces as vertex
index lists, so code written for those tools takes ffp's result as it is.
"""

import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

import ffp

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
out = sys.argv[1] if len(sys.argv) > 1 else "ffp_nominal.png"

sol = ffp.solve_case(os.path.join(ROOT, "data", "cases", "anymal_b_nominal_LF.json"))
vertices, A, b = sol.vertices, sol.A, sol.b
value, direction = sol.min_force
print(f"{sol.status}: {len(b)} facets, {len(vertices)} vertices")
print(f"smallest infeasible force {value:.2f} N along {np.round(direction, 3)}")
print(f"largest push forward {sol.ray_max([1, 0, 0]):.1f} N, down {sol.ray_max([0, 0, -1]):.1f} N")

# Faces: the vertices on each facet, ordered around its normal.
faces = []
for a, bk in zip(A, b):
    on = np.flatnonzero(np.abs(vertices @ a - bk) <= 1e-6 * max(1.0, abs(bk)))
    c = vertices[on].mean(axis=0)
    e1 = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    d = vertices[on] - c
    faces.append(on[np.argsort(np.arctan2(d @ e2, d @ e1))])

fig = plt.figure(figsize=(7, 6))
ax = fig.add_subplot(projection="3d")
ax.add_collection3d(
    Poly3DCollection([vertices[f] for f in faces], facecolor=(0.85, 0.2, 0.2, 0.35), edgecolor="k", linewidth=0.5)
)
ax.scatter(*vertices.T, s=6, color="k")
ax.quiver(0, 0, 0, *(value * direction), color="b", linewidth=2)
lim = np.abs(vertices).max() * 1.05
ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), xlabel="fx (N)", ylabel="fy (N)", zlabel="fz (N)")
ax.set_title("ANYmal B, LF lifted: feasible force polytope (ffp)")
fig.savefig(out, dpi=110, bbox_inches="tight")
print(f"wrote {out}")
