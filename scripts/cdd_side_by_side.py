"""ffp against float cddlib's lift-and-project, in one run on one machine.

The paper's route with cdd: the lift {(f, lambda)} (torque boxes, friction
pyramids, the six equilibrium equalities; written by `ffp solve
--write-lift`) to its vertices (H -> V), their forces f, and the hull of
those (V -> H). Timed per case (median of --repeat runs) beside `ffp bench
--method lifted` on the same case, and the facet counts compared.

Run with scripts/cdd_side_by_side.sh, which makes the virtual environment
(pycddlib 2.1.8.post1 from PyPI, which builds its bundled cddlib) and the
release binary.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cdd

ROOT = Path(__file__).resolve().parent.parent


def read_ine(path):
    """Rows [b, -a] of an .ine file and its linearity indices (0-based)."""
    lines = path.read_text().splitlines()
    lin = set()
    rows = []
    inside = False
    for line in lines:
        words = line.split()
        if not words:
            continue
        if words[0] == "linearity":
            lin = {int(w) - 1 for w in words[2:]}
        elif words[0] == "begin":
            inside = True
        elif words[0] == "end":
            break
        elif inside and words[-1] != "real":
            rows.append([float(w) for w in words])
    return rows, lin


def lift_and_project(rows, lin):
    """Facets of the projection onto the first three coordinates, by cdd
    (float): None when cdd fails or returns something unusable."""
    mat = cdd.Matrix(rows, number_type="float")
    mat.rep_type = cdd.RepType.INEQUALITY
    mat.lin_set = frozenset(lin)
    gens = cdd.Polyhedron(mat).get_generators()
    points = [gens[i][1:4] for i in range(gens.row_size) if gens[i][0] == 1.0]
    if len(points) < 4:
        return None
    vmat = cdd.Matrix([[1.0] + list(p) for p in points], number_type="float")
    vmat.rep_type = cdd.RepType.GENERATOR
    hull = cdd.Polyhedron(vmat).get_inequalities()
    hull.canonicalize()
    return hull.row_size - len(hull.lin_set)


def ffp(*args):
    exe = ROOT / "target" / "release" / "ffp"
    out = subprocess.run([str(exe), *args], capture_output=True, text=True, check=True)
    return out.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--runs", type=int, default=2000, help="ffp bench --runs")
    args = ap.parse_args()
    cases = args.cases or [
        ROOT / "tests" / "cases" / f"{n}.json"
        for n in [
            "b01_nominal_LF",
            "b09_shift_LF_raise_fwd",
            "b17_roll_p02_LF",
            "b29_near_singular_LF",
            "c01_nominal_LF",
        ]
    ]
    print(
        "| case | cdd lift-and-project (ms) | cdd facets | ffp lifted median (us) "
        "| ffp facets | ratio (where cdd's facets agree) |"
    )
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            lift = Path(tmp) / "lift.ine"
            solved = json.loads(ffp("solve", str(case), "--json", "--write-lift", str(lift)))
            rows, lin = read_ine(lift)
            times, facets = [], None
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                try:
                    facets = lift_and_project(rows, lin)
                except Exception as e:  # cdd's float arithmetic can fail
                    facets = f"failed ({type(e).__name__})"
                times.append(time.perf_counter() - t0)
            bench = json.loads(
                ffp("bench", str(case), "--method", "lifted", "--runs", str(args.runs), "--json")
            )
            cdd_ms = statistics.median(times) * 1e3
            ffp_us = bench["median_us"]
            agree = facets == solved["n_facets"]
            ratio = f"{cdd_ms * 1e3 / ffp_us:.0f}x" if agree else "- (cdd wrong)"
            print(
                f"| {case.stem} | {cdd_ms:.1f} | {facets} | {ffp_us:.1f} | "
                f"{solved['n_facets']} | {ratio} |"
            )
            sys.stdout.flush()


if __name__ == "__main__":
    main()
