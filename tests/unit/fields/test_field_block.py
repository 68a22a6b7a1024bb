"""The field block: casadi gradient vs finite differences of V, MX/SX composition,
the spline vs its numpy twin, guidance modes and the analytic fields."""

import argparse
import re

import casadi as ca
import numpy as np
import pytest
import yaml

from cosim.fields import FieldError, SolverSpec, Workspace, WorkspaceSpec, load_field, solve
from cosim.fields.block import grid_spline
from cosim.fields.command import run


def fd_gradient(field, p, h=1e-5):
    """Central differences of V from the block itself."""
    e = np.eye(2) * h
    v = lambda q: field.evaluate(q)[0]  # noqa: E731
    return np.column_stack([-(v(p + e[0]) - v(p - e[0])) / (2 * h), -(v(p + e[1]) - v(p - e[1])) / (2 * h)])


def free_points(field, n, seed=0, margin=0.6):
    rng = np.random.default_rng(seed)
    ws = field.workspace
    out = []
    while len(out) < n:
        p = rng.uniform([ws.extent[0], ws.extent[2]], [ws.extent[1], ws.extent[3]])
        ring = p + margin * np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [0, 0]])
        if not ws.inside_obstacle(ring).any():
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize("name", ["neumann.yaml", "costmap.yaml", "cluttered_7_10.yaml"])
def test_casadi_gradient_matches_finite_differences_of_V(studies, name):
    field = load_field(studies / name)
    if field.guidance.mode != "gradient":
        field = load_field({**__import__("yaml").safe_load((studies / name).read_text()), "guidance": {"mode": "gradient"}},
                           base=studies)
    p = free_points(field, 40)
    V, gx, gy = field.evaluate(p)
    if field.solution.log_u is not None:  # Dirichlet: V = 1 to double precision far away; compare where it is not
        keep = 1 - V > 1e-4
        p, gx, gy = p[keep], gx[keep], gy[keep]
        assert len(p) >= 5
    fd = fd_gradient(field, p)
    scale = np.abs(fd).max()
    np.testing.assert_allclose(np.column_stack([gx, gy]), fd, atol=1e-5 * scale + 1e-9, rtol=1e-4)


def test_dirichlet_direction_is_grad_log_u_and_matches_spline_twin(studies):
    field = load_field(studies / "maze.yaml")
    p = free_points(field, 50, margin=0.3)
    _, gx, gy = field.evaluate(p)
    d = field.direction(p)
    # normalized guidance: direction of grad log U at unit speed away from the target
    n = d / np.linalg.norm(d, axis=1, keepdims=True)
    far = np.linalg.norm(p - field.target, axis=1) > 5
    # the block's spline of log U and its twin differ by their interpolation error: measured 0.0064
    np.testing.assert_allclose(np.column_stack([gx, gy])[far], n[far], atol=0.01)
    np.testing.assert_allclose(np.hypot(gx, gy)[far], 1.0, atol=0.01)


def test_block_composes_symbolically_and_differentiates(studies):
    field = load_field(studies / "costmap.yaml")
    x, th = ca.MX.sym("x", 2), ca.MX.sym("th")
    V, gx, gy = field.function(x[0], x[1])
    heading_error = ca.atan2(gy, gx) - th  # e.g. eq 15's arg(-grad V) - theta
    f = ca.Function("f", [x, th], [heading_error, ca.jacobian(V, x)])
    p = np.array([20.3, 12.7])
    err, jac = f(p, 0.1)
    h = 1e-5
    v = lambda q: float(field.function(q[0], q[1])[0])  # noqa: E731
    fd = [(v(p + h * e) - v(p - h * e)) / (2 * h) for e in np.eye(2)]
    np.testing.assert_allclose(np.asarray(jac).ravel(), fd, rtol=1e-5)
    _, gx0, gy0 = field.evaluate(p[None])
    assert float(err) == pytest.approx(np.arctan2(gy0[0], gx0[0]) - 0.1)


def test_normalized_guidance_has_unit_speed_and_stops_at_target(studies):
    field = load_field(studies / "cluttered_7_10.yaml")
    r = field.guidance.radius
    p = free_points(field, 30)
    _, gx, gy = field.evaluate(p)
    rho = np.linalg.norm(p - field.target, axis=1)
    np.testing.assert_allclose(np.hypot(gx, gy), field.guidance.scale * rho / np.sqrt(rho ** 2 + r ** 2), rtol=1e-6)
    _, gx, gy = field.evaluate(field.target[None])
    assert abs(gx[0]) < 1e-9 and abs(gy[0]) < 1e-9


def test_point_attractor_7_1(studies):
    field = load_field(studies / "point_7_1.yaml")
    x, y = ca.SX.sym("x"), ca.SX.sym("y")  # analytic fields accept SX
    V, gx, gy = field.function(x, y)
    f = ca.Function("f", [x, y], [V, gx, gy])
    out = [float(o) for o in f(0.3, -0.4)]
    assert out == pytest.approx([0.5 * (0.7 ** 2 + 0.4 ** 2), 0.7, 0.4])  # V = |X - X_T|^2 / 2, target (1, 0)


@pytest.mark.parametrize("name,sign", [("centerline_7_2.yaml", 1), ("centerline_7_11_reverse.yaml", -1)])
def test_centerline_7_2_and_7_11(studies, name, sign):
    field = load_field(studies / name)
    p = np.array([[-3.0, 0.5], [2.0, -1.0], [0.0, 0.0]])
    V, gx, gy = field.evaluate(p)
    np.testing.assert_allclose(gx, sign * 1.0)
    np.testing.assert_allclose(gy, -p[:, 1])
    np.testing.assert_allclose(V, -sign * p[:, 0] + 0.5 * p[:, 1] ** 2)


def test_formula_field(studies):
    field = load_field(studies / "formula.yaml")
    p = np.array([[1.0, 2.0], [-0.5, 0.25]])
    V, gx, gy = field.evaluate(p)
    np.testing.assert_allclose(V, 0.5 * (p ** 2).sum(axis=1))
    np.testing.assert_allclose(gx, -p[:, 0] - 0.5 * p[:, 1])
    np.testing.assert_allclose(gy, -p[:, 1] + 0.5 * p[:, 0])
    only_v = load_field({"type": "formula", "V": "a * x**2 + sin(y)", "parameters": {"a": 2.0}})
    _, gx, gy = only_v.evaluate(np.array([[0.5, 0.3]]))
    assert (gx[0], gy[0]) == pytest.approx((-2.0, -np.cos(0.3)))


@pytest.mark.parametrize("formula,pattern", [
    ("__import__('os').system('true')", "not allowed|unknown function"),
    ("x.real", "Attribute is not allowed"),
    ("z + 1", "unknown name 'z'"),
    ("open(x)", "unknown function 'open'"),
    ("x +", "cannot parse"),
])
def test_formula_rejects_anything_but_named_math(formula, pattern):
    with pytest.raises(FieldError, match=pattern):
        load_field({"type": "formula", "V": formula})


@pytest.mark.parametrize("formula,pattern", [
    ("sin(x, y)", r"V: sin\(\) takes 1 argument, got 2"),
    ("1/0", "V: cannot evaluate '1/0': ZeroDivisionError"),
    ("10**10**10", "V: cannot evaluate .*OverflowError"),
    ("tanh(x) * pi + min(x, y) + sign(y)", None),  # one vocabulary with study expressions
])
def test_cosim_field_reports_bad_formulas_without_a_traceback(tmp_path, capsys, formula, pattern):
    path = tmp_path / "f.yaml"
    path.write_text(f'type: formula\nV: "{formula}"\n')
    code = run(argparse.Namespace(field=path, out=tmp_path / "out", no_plot=True))
    err = capsys.readouterr().err
    if pattern is None:
        assert code == 0, err
        return
    assert code == 2 and err.startswith(f"error: {path}: ") and "Traceback" not in err
    assert re.search(pattern, err), err


def test_grid_V_is_the_documented_quasi_interpolant_not_the_cell_values(studies):
    """Field docstring: at a cell centre V = 1 - exp((1,4,1)/6 x (1,4,1)/6 average of log U), so V(X_T) != 0."""
    field = load_field(studies / "cluttered_7_10.yaml")
    sol, ws = field.solution, field.workspace
    i, j = ws.cell_of(ws.target)
    assert sol.V[i, j] == 0.0
    w = np.outer([1, 4, 1], [1, 4, 1]) / 36.0
    want = 1 - np.exp((w * sol.log_u[i - 1:i + 2, j - 1:j + 2]).sum())  # the target's neighbours are free
    V_centre = field.evaluate(np.array([[ws.x[j], ws.y[i]]]))[0][0]
    assert V_centre == pytest.approx(want, rel=1e-12) and 0.1 < V_centre < 0.3
    assert 0.2 < field.evaluate(field.target[None])[0][0] < 0.35


def test_sink_is_at_the_exact_target_point_not_the_target_cell_centre(studies):
    """7.10: the target (40, 40) lies on a cell corner (cells of 0.25 m, centre 40.125): within one cell
    the guidance points straight at X_T, beyond two cells it is the grid's own direction, and a robot
    following the normalized guidance comes to rest at X_T itself."""
    field = load_field(studies / "cluttered_7_10.yaml")
    ws = field.workspace
    i, j = ws.cell_of(field.target)
    centre = np.array([ws.x[j], ws.y[i]])
    assert np.linalg.norm(centre - field.target) == pytest.approx(0.125 * np.sqrt(2))
    ang = np.linspace(0, 2 * np.pi, 13)[:-1]
    ring = field.target + 0.8 * ws.hx * np.column_stack([np.cos(ang), np.sin(ang)])
    _, gx, gy = field.evaluate(ring)
    inward = (field.target - ring) / np.linalg.norm(field.target - ring, axis=1, keepdims=True)
    np.testing.assert_allclose(np.column_stack([gx, gy]) / np.hypot(gx, gy)[:, None], inward, atol=1e-12)
    np.testing.assert_allclose(field.direction(ring), inward, atol=1e-12)  # the numpy twin agrees
    far = field.target + 3.0 * ws.hx * np.column_stack([np.cos(ang), np.sin(ang)])
    g = grid_spline(field.solution).gradient(far)
    np.testing.assert_allclose(field.direction(far), g / np.linalg.norm(g, axis=1, keepdims=True), atol=1e-12)
    # closed loop X' = g(X) (RK4) from 3 m away: converges on X_T, not on the cell centre 0.177 m off
    f = lambda q: np.column_stack(field.evaluate(q[None])[1:]).ravel()  # noqa: E731
    q, dt = field.target + np.array([-2.4, -1.8]), 0.05
    for _ in range(800):
        k1 = f(q)
        k2 = f(q + 0.5 * dt * k1)
        k3 = f(q + 0.5 * dt * k2)
        q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + f(q + dt * k3))
    assert np.linalg.norm(q - field.target) < 1e-6


def test_gradient_mode_sink_is_at_the_target_point_too(studies):
    data = yaml.safe_load((studies / "cluttered_7_10.yaml").read_text())
    field = load_field({**data, "guidance": {"mode": "gradient"}}, base=studies)
    p = field.target + np.array([[0.1, 0.05], [-0.12, 0.0]])
    _, gx, gy = field.evaluate(p)
    inward = (field.target - p) / np.linalg.norm(field.target - p, axis=1, keepdims=True)
    np.testing.assert_allclose(np.column_stack([gx, gy]) / np.hypot(gx, gy)[:, None], inward, atol=1e-12)


def test_field_plot_has_units_labelled_contours_and_the_legend_off_the_workspace(studies):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cosim.fields import gradient_path, plot_field

    field = load_field(studies / "cluttered_7_10.yaml")
    ax = plot_field(field, path=gradient_path(field))
    ax.figure.canvas.draw()
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert len(ax.texts) >= 3  # contour labels (log10(1 - V) values)
    legend = ax.get_legend().get_window_extent()
    assert legend.y1 <= ax.get_window_extent().y0  # entirely below the workspace
    plt.close(ax.figure)


def test_compiled_spline_gradient_matches_scipy_and_casadi(studies):
    """GridSpline.gradient (compiled uniform-knot de Boor) against scipy's NdBSpline derivative and the
    block's CasADi B-spline on the maze, inside, on and beyond the extent (clamped)."""
    import casadi as ca

    ws = Workspace(WorkspaceSpec(**{**yaml.safe_load((studies / "maze.yaml").read_text())["workspace"],
                                    "resolution": 0.5}), base=studies)
    spline = grid_spline(solve(ws, SolverSpec()))
    rng = np.random.default_rng(3)
    pts = np.vstack([rng.uniform(-2, 51, (3000, 2)), [[0, 0], [49, 49], [0, 49], [49, 0], [24.5, 24.5]]])
    got = spline.gradient(pts)
    p = spline.clamp(pts)
    from scipy.interpolate import NdBSpline

    nd = NdBSpline((spline.tx, spline.ty), spline.coefficients.T, 3)
    scipy_g = np.column_stack([nd(p, nu=(1, 0)), nd(p, nu=(0, 1))])
    x, y, s, dsx, dsy = spline.casadi("check")
    grad = ca.Function("g", [x, y], [dsx, dsy])
    casadi_g = np.column_stack([np.asarray(v).ravel() for v in grad(pts[:, 0], pts[:, 1])])
    scale = np.abs(scipy_g).max()
    assert np.abs(got - scipy_g).max() <= 1e-13 * scale  # measured 6e-16 relative
    # everywhere, the extent's edges and corners included (differentiating s through the clamp halved them)
    on_edge = (pts[:, 0] == 0) | (pts[:, 0] == 49) | (pts[:, 1] == 0) | (pts[:, 1] == 49)
    assert on_edge.sum() == 4 and np.abs(scipy_g[on_edge]).max() > 0
    assert np.abs(got - casadi_g).max() <= 1e-12 * scale
    inner = ca.Function("g2", [x, y], [ca.gradient(s, x), ca.gradient(s, y)])  # s itself: the same inside
    inside = (pts[:, 0] > 0) & (pts[:, 0] < 49) & (pts[:, 1] > 0) & (pts[:, 1] < 49)
    through = np.column_stack([np.asarray(v).ravel() for v in inner(pts[:, 0], pts[:, 1])])
    assert inside.sum() > 2000 and np.abs(got - through)[inside].max() <= 1e-12 * scale


def test_plot_images_are_pooled_keeping_one_cell_walls():
    """Obstacle images are max-pooled to at most IMAGE_CELLS per axis (matplotlib resampled a 2048^2 image
    for 5 s): a wall one cell thick stays visible, a small image is drawn as it is."""
    from cosim.fields.plot import IMAGE_CELLS, pooled

    walls = np.zeros((3001, 2500), bool)
    walls[:, 1234] = True  # one column of cells
    walls[2999, 7] = True  # one cell in the last, partial block
    out = pooled(walls)
    assert max(out.shape) <= IMAGE_CELLS and out.shape == (-(-3001 // 3), -(-2500 // 3))
    assert out[:, 1234 // 3].all() and out.sum() == out.shape[0] + 1 and out[2999 // 3, 7 // 3]
    small = np.eye(5, dtype=bool)
    assert pooled(small) is small
    gamma = np.arange(2048 * 2048, dtype=float).reshape(2048, 2048)
    assert np.isclose(pooled(gamma, np.mean)[0, 0], gamma[:2, :2].mean())
