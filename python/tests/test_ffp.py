"""ffp from Python against the reference cases, the file path, the table
and bad inputs. Tolerances are the Rust tests' (tests/ffp_cases.rs,
tests/cases.rs): values within 1e-9 relative to max(1, |x|), normals and
vertices within 1e-9."""

import glob
import json
import math
import os
import threading

import numpy as np
import pytest

import ffp

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CASES = sorted(glob.glob(os.path.join(ROOT, "tests", "cases", "*.json")))
TOL = 1e-9


def rel(a, b):
    return abs(a - b) / max(1.0, abs(a), abs(b))


def close_tree(got, want, tol, at=""):
    """Numbers within tol (relative to max(1, |x|)), the rest equal."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and set(got) >= set(want), at
        for k in want:
            close_tree(got[k], want[k], tol, f"{at}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), at
        for i, (g, w) in enumerate(zip(got, want)):
            close_tree(g, w, tol, f"{at}[{i}]")
    elif isinstance(want, bool) or want is None or isinstance(want, str):
        assert got == want, f"{at}: {got!r} vs {want!r}"
    else:
        assert rel(got, want) <= tol, f"{at}: {got} vs {want}"


def same_rows(got, want):
    """Facets as sets: each wanted (normal, offset) has a match."""
    for w in want:
        assert any(
            max(abs(a - b) for a, b in zip(g["normal"], w["normal"])) <= TOL
            and rel(g["offset"], w["offset"]) <= TOL
            for g in got
        ), f"facet {w} missing"


def compare_ffp(got, want):
    assert got["status"] == want["status"]
    assert got["dim"] == want["dim"]
    assert got["zero_inside"] == want["zero_inside"]
    assert got["n_facets"] == want["n_facets"]
    assert got["n_vertices"] == want["n_vertices"]
    same_rows(got["facets"], want["facets"])
    assert len(got["equalities"]) == len(want["equalities"])
    for w in want["vertices"]:
        assert any(max(abs(a - b) for a, b in zip(g, w)) <= TOL for g in got["vertices"]), w
    for k, w in want["ray_max"].items():
        g = got["ray_max"][k]
        assert (g is None) == (w is None), k
        if w is not None:
            assert rel(g, w) <= TOL, (k, g, w)
    if want["min_offset"] is not None:
        assert rel(got["min_offset"]["value"], want["min_offset"]["value"]) <= TOL
    for g, w in zip(got["support"]["values"], want["support"]["values"]):
        assert (g is None) == (w is None)
        if w is not None:
            assert rel(g, w) <= TOL


@pytest.mark.parametrize("path", CASES, ids=os.path.basename)
def test_every_reference_case_matches_its_expected_values(path):
    expected = json.load(open(path))["expected"]
    compare_ffp(ffp.solve_case(path).to_dict(), expected["ffp"])
    close_tree(ffp.model_case(path).to_dict(), expected["model"], TOL)


@pytest.mark.parametrize("path", CASES, ids=os.path.basename)
def test_python_values_give_the_file_answer(path):
    case = json.load(open(path))
    fields = dict(case["input"])
    urdf = os.path.join(os.path.dirname(path), fields.pop("urdf"))
    legs = fields.pop("legs", None)
    robot = ffp.Robot.from_urdf(urdf, legs)
    # numpy values where a user would have them.
    fields["base_position"] = np.array(fields["base_position"])
    got = robot.solve(**fields).to_dict()
    assert got == ffp.solve_case(path).to_dict()


DYN = sorted(glob.glob(os.path.join(ROOT, "tests", "cases", "dynamics", "*.json")))


@pytest.mark.parametrize("path", DYN, ids=os.path.basename)
def test_dynamics_match_the_reference(path):
    """By coordinate name: the reference orders the joints its own way."""
    want = json.load(open(path))["expected"]["dynamics"]
    got = ffp.dynamics_case(path)
    assert sorted(got["coordinates"]) == sorted(want["coordinates"])
    idx = [got["coordinates"].index(c) for c in want["coordinates"]]

    def cols(rows):
        return [[r[i] for i in idx] for r in rows]

    close_tree([[got["M"][i][j] for j in idx] for i in idx], want["M"], TOL, "M")
    for k in ("h", "gravity_forces"):
        close_tree([got[k][i] for i in idx], want[k], TOL, k)
    close_tree(cols(got["manip_foot_frame_jacobian"]), want["manip_foot_frame_jacobian"], TOL, "J_foot")
    for leg, w in want["contacts"].items():
        close_tree(cols(got["contacts"][leg]["J"]), w["J"], TOL, f"{leg}.J")
        close_tree(got["contacts"][leg]["Jdot_v"], w["Jdot_v"], TOL, f"{leg}.Jdot_v")


def test_the_solution_answers_like_its_facets():
    s = ffp.solve_case(CASES[0])
    assert s.status == "ok" and s.A.shape == (len(s.b), 3) and s.vertices.shape[1] == 3
    rng = np.random.default_rng(7)
    for f in rng.normal(scale=80.0, size=(200, 3)):
        m = float(np.min(s.b - s.A @ f))
        assert abs(s.margin(f) - m) <= 1e-9
        assert s.contains(f) == (m >= -1e-9)
    # Vertices on the boundary, the ray's end on it.
    assert np.all(s.A @ s.vertices.T <= s.b[:, None] + 1e-9)
    for u in rng.normal(size=(50, 3)):
        r = s.ray_max(u)
        u = u / np.linalg.norm(u)
        assert r is not None and abs(s.margin(r * u)) <= 1e-7
    value, direction = s.min_force
    assert abs(value - np.min(s.b)) <= 1e-9 and abs(np.linalg.norm(direction) - 1) < 1e-12


def test_an_empty_ffp_names_what_cannot_hold_together():
    # B random configuration #112 of 400: no balance (tests/cli.rs has the
    # same file through the CLI).
    s = ffp.solve_case(os.path.join(ROOT, "tests", "configs", "empty_no_balance.json"))
    assert s.status == "empty" and s.dim == -1
    assert "cannot hold together" in s.reason and "LF_KFE" in s.reason
    c = s.certificate
    assert c["violation"] > 1.0
    assert abs(sum(r["weight"] for r in c["rows"]) - 1.0) < 1e-9
    assert any(r["kind"] == "torque_upper" and r["joint"] == "LF_KFE" for r in c["rows"])
    d = s.to_dict()
    assert d["status"] == "empty" and d["certificate"] == c and d["reason"] == s.reason
    ok = ffp.solve_case(CASES[0])
    assert ok.reason is None and ok.certificate is None and "certificate" not in ok.to_dict()


def test_limits_give_each_facet_and_name_it():
    c = ffp.Configuration.load(CASES[0])
    s = c.solve()
    for a, b in zip(s.A, s.b):
        lim = c.limits(a)
        assert rel(lim["support"], b) <= 1e-6
        assert lim["rows"] and abs(sum(r["weight"] for r in lim["rows"]) - 1.0) < 1e-9
        kinds = {"slips", "unloads", "torque_limit", "force_halfspace"}
        assert lim["effects"] and all(e["effect"] in kinds for e in lim["effects"])
        assert "would" in lim["cause"]
    with pytest.raises(ffp.FfpError):
        c.limits([0.0, 0.0, 0.0])


def test_solve_many_equals_one_by_one_in_any_thread_count():
    configs = [ffp.Configuration.load(p) for p in CASES] * 5
    one = [c.solve().to_dict() for c in configs]
    for threads in (1, 2):
        many = ffp.solve_many(configs, threads=threads)
        assert [s.to_dict() for s in many] == one


def test_table_queries_equal_the_cells(tmp_path):
    out = tmp_path / "b.ffpt"
    calls = []
    n = ffp.sweep(os.path.join(ROOT, "data", "sweeps", "anymal_b_lf.toml"), out,
                  progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (n, n)
    t = ffp.Table(out)
    assert t.n_cells == n and len(t.axes) >= 1
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(300):
        key = [rng.uniform(lo, hi) for _, lo, hi, _ in t.axes]
        f = rng.normal(scale=60.0, size=3)
        try:
            ans = t.margin(key, f)
        except ffp.FfpError as e:
            assert "NoPolytope" in str(e)
            continue
        cell = t.cell(ans["cell"])
        a, b = cell["A"], np.array(cell["b"])
        assert abs(ans["value"] - float(np.min(b - a @ f))) <= 1e-9
        assert t.contains(key, f) == (ans["value"] >= 0.0) or abs(ans["value"]) < 1e-9
        try:
            safe, about = t.margin_simplex(key, f), t.margin_blend(key, f)
        except ffp.FfpError as e:
            assert "NoPolytope" in str(e)
        else:
            # The estimate averages the corners the bound takes the least of.
            assert safe["value"] <= about["value"] + 1e-9
            # The bounded blend is the estimate minus its box's bound.
            try:
                bounded = t.margin_bounded(key, f)
            except ffp.FfpError as e:
                assert "NoBound" in str(e)
            else:
                # A negative answer estimates how far outside (not a bound).
                if bounded["value"] >= 0.0:
                    assert bounded["value"] <= about["value"] + 1e-12
        u = f / np.linalg.norm(f)
        along = a @ u
        # The largest t >= 0 with t u inside: the ray's interval [lo, hi].
        lo, hi = 0.0, math.inf
        for ak, bk in zip(along, b):
            if ak > 1e-12:
                hi = min(hi, bk / ak)
            elif ak < -1e-12:
                lo = max(lo, bk / ak)
            elif bk < 0:
                hi = -math.inf
        want = hi if math.isfinite(hi) and hi >= lo else None
        got = t.max_force_along(key, u)
        assert (got is None) == (want is None)
        if want is not None:
            assert abs(got - want) <= 1e-9 * max(1.0, want)
        checked += 1
    assert checked >= 100


def test_bad_inputs_raise_with_the_message(tmp_path):
    with pytest.raises(ffp.FfpError, match="nope.json"):
        ffp.solve_case(tmp_path / "nope.json")
    with pytest.raises(ffp.FfpError, match="method"):
        ffp.solve_case(CASES[0], method="fast")
    case = json.load(open(CASES[0]))
    fields = dict(case["input"])
    urdf = os.path.join(os.path.dirname(CASES[0]), fields.pop("urdf"))
    robot = ffp.Robot.from_urdf(urdf)
    with pytest.raises(ffp.FfpError, match="input.mu"):
        robot.configure(**{**fields, "mu": -1.0})
    with pytest.raises(ffp.FfpError, match="input.pyramid_faces"):
        robot.configure(**{**fields, "pyramid_faces": 2})
    with pytest.raises(ffp.FfpError, match="input.colour"):
        robot.configure(**{**fields, "colour": "red"})
    with pytest.raises(ffp.FfpError, match="base_position"):
        robot.configure(**{**fields, "base_position": [0.0, float("nan"), 0.5]})
    s = ffp.solve_case(CASES[0])
    with pytest.raises(ffp.FfpError, match="three numbers"):
        s.margin([1.0, 2.0])
    with pytest.raises(ffp.FfpError, match="zero vector"):
        s.ray_max([0.0, 0.0, 0.0])
    bad = tmp_path / "bad.ffpt"
    bad.write_bytes(b"not a table")
    with pytest.raises(ffp.FfpError, match="bad.ffpt"):
        ffp.Table(bad)
    with pytest.raises(ffp.FfpError, match="cannot read"):
        ffp.Robot.from_urdf(tmp_path / "none.urdf")


def test_the_bound_keeps_the_commanded_force_in_the_shrunk_ffp():
    s = ffp.solve_case(CASES[0])
    k, shrink = 500.0, 0.8
    bound = ffp.Bound(stiffness=k, shrink=shrink, scaling=8.0)
    for u in np.random.default_rng(3).normal(size=(40, 3)):
        u /= np.linalg.norm(u)
        out = bound.update(0.2 * u, [0.0, 0.0, 0.0], True, A=s.A, b=s.b)
        assert out["status"] == "ok"
        f = k * np.array(out["foot_offset"])
        assert np.all(s.A @ f <= shrink * s.b + 1e-6), (u, f)
        assert out["outside"]
        # The device pushes the hand back towards the bound.
        assert np.dot(out["device_force"], u) < 0
    inside = bound.update([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], False, A=s.A, b=s.b)
    assert not inside["outside"] and inside["foot_offset"] == [0.0, 0.0, 0.0]
    with pytest.raises(ffp.FfpError, match="A and b"):
        bound.update([0, 0, 0], [0, 0, 0])
    with pytest.raises(ffp.FfpError, match="colour"):
        ffp.Bound(colour=1)
