"""criterion.h_scale: a positive multiple of h (same zero set), and its "auto" value."""
from __future__ import annotations

import math

import numpy as np
import pytest

import avsc
from avsc.control.criterion import extended_state
from avsc.control.hscale import auto_h_scale, axis_mobilities, reference_configuration, rod_metric
from avsc.sim.models import build_models, criterion_row
from avsc.robot.kinematics import end_effector, link_points
from avsc.robot.plant import mass_matrix
from avsc.scenario import Criterion, ScenarioError, load_scenario


def _scene(n, seed):
    """Random arm with obstacles 0.01-0.08 m from links 1 and 2 (barrier active) and random rates."""
    rng = np.random.default_rng(seed)
    L = rng.uniform(0.3, 0.7, n)
    q = rng.uniform(-1.5, 1.5, n)
    dq = rng.uniform(-2.0, 2.0, n)
    P = link_points(L, q)
    opos, ovel = [], []
    for link in (0, 1):
        a, b = P[link], P[link + 1]
        t = (b - a) / np.linalg.norm(b - a)
        nrm = np.array([-t[1], t[0]]) * rng.choice([-1.0, 1.0])
        opos.append(a + rng.uniform(0.2, 0.8) * (b - a) + nrm * (0.05 + rng.uniform(0.01, 0.08)))
        ovel.append(rng.uniform(-0.5, 0.5, 2))
    mask = np.zeros((2, n))
    mask[0, 0] = mask[1, 1] = 1.0
    return L, q, dq, np.array(opos), np.array(ovel), np.full(2, 0.05), mask


def _ext(scene, c, q=None):
    L, q0, dq, opos, ovel, orad, mask = scene
    crit = criterion_row(Criterion(k_q=1.3, k_obstacle=2.0, d0=0.1, h_scale=c))
    return extended_state(L, q0 if q is None else q, dq, opos, ovel, orad, mask, crit)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_scaled_h_is_a_positive_multiple_on_random_states(n):
    rng = np.random.default_rng(100 + n)
    for seed in range(20):
        scene = _scene(n, 1000 * n + seed)
        X1, Xd1, Je1, cl1 = _ext(scene, 1.0)
        assert np.all(cl1[0, 0] < 0.1) and cl1[1, 1] < 0.1  # the barrier contributes to h
        c = float(10.0 ** rng.uniform(-2, 1))
        Xc, Xdc, Jec, clc = _ext(scene, c)
        # the task rows are untouched, bit for bit
        np.testing.assert_array_equal(Xc[:2], X1[:2])
        np.testing.assert_array_equal(Xdc[:2], Xd1[:2])
        np.testing.assert_array_equal(Jec[:2], Je1[:2])
        np.testing.assert_array_equal(clc, cl1)
        # h, its rate and its Jacobian rows are c times the unscaled ones
        np.testing.assert_allclose(Xc[2:], c * X1[2:], rtol=1e-12, atol=1e-15 * c * np.abs(X1[2:]).max())
        np.testing.assert_allclose(Xdc[2:], c * Xd1[2:], rtol=1e-12, atol=1e-12 * c * np.abs(Xd1[2:]).max())
        np.testing.assert_allclose(Jec[2:], c * Je1[2:], rtol=1e-12, atol=1e-12 * c * np.abs(Je1[2:]).max())
        big = np.abs(X1[2:]) > 1e-12
        np.testing.assert_array_equal(np.sign(Xc[2:][big]), np.sign(X1[2:][big]))


def _bisect(f, a, b, iters=200):
    fa = f(a)
    for _ in range(iters):
        m = 0.5 * (a + b)
        fm = f(m)
        if fm == 0.0 or b - a < 1e-15:
            return m
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
        else:
            b = m
    return 0.5 * (a + b)


@pytest.mark.parametrize("c", [0.05, 0.363, 4.0])
def test_zero_set_of_h_is_unchanged(c):
    """Points where the unscaled h = 0 (found by bisection along the self-motion) are zeros of c h."""
    found = 0
    for seed in range(30):
        scene = _scene(3, 7000 + seed)
        q0 = scene[1]
        N = np.cross(*_ext(scene, 1.0)[2][:2])  # null-space direction of J (n = 3)
        N /= np.linalg.norm(N)

        def h(t, scale):
            return _ext(scene, scale, q0 + t * N)[0][2]

        ts = np.linspace(-0.6, 0.6, 25)
        hs = np.array([h(t, 1.0) for t in ts])
        # clearance of the constrained pairs; a link through an obstacle's centre makes h jump
        cl = np.array([min(_ext(scene, 1.0, q0 + t * N)[3][j, j] for j in (0, 1)) for t in ts])
        for i in np.nonzero((np.sign(hs[:-1]) * np.sign(hs[1:]) < 0) & (cl[:-1] > 0) & (cl[1:] > 0))[0]:
            t0 = _bisect(lambda t: h(t, 1.0), ts[i], ts[i + 1])
            scale = np.abs(hs).max()
            assert abs(h(t0, 1.0)) < 1e-12 * scale
            assert abs(h(t0, c)) < 1e-12 * c * scale
            # on either side the scaled h has the sign of the unscaled one
            for dt in (-1e-3, 1e-3):
                assert np.sign(h(t0 + dt, c)) == np.sign(h(t0 + dt, 1.0)) != 0.0
            found += 1
    assert found >= 10


def test_paper_law_unchanged_in_the_paper_scene():
    # the paper scene pins the law as printed: h_scale 1, cubic barrier (p = 3), no scale c(q, xo) (nu = 0)
    md = build_models(load_scenario("paper"))
    np.testing.assert_array_equal(md.crit, [1.0, 2.0, 0.1, 3.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.15])  # nor the h-rate bound, nor the safety weights, nor the dampers
    assert load_scenario("paper").criterion.h_scale == 1.0
    md2 = build_models(load_scenario("paper", ["criterion.h_scale=0.5"]))
    np.testing.assert_array_equal(md2.crit, [0.5, 1.0, 0.1, 3.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.15])


@pytest.mark.parametrize("seed", range(5))
def test_rod_metric_is_the_mass_matrix_of_unit_density_rods(seed):
    """Against the plant's composite-rigid-body mass matrix (an independent algorithm)."""
    rng = np.random.default_rng(seed)
    n = 3 + seed % 3
    L = rng.uniform(0.2, 0.9, n)
    q = rng.uniform(-np.pi, np.pi, n)
    dyn = np.column_stack([L, L, L / 2, L**3 / 12])
    np.testing.assert_allclose(rod_metric(L, q), mass_matrix(dyn, q), rtol=1e-12, atol=1e-14)


def _two_link_ik(L, center, q1):
    """Both elbow solutions of joints 2, 3 reaching ``center`` for a given q1 (None if out of reach)."""
    p1 = L[0] * np.array([np.cos(q1), np.sin(q1)])
    d = np.asarray(center) - p1
    D2 = d @ d
    cos3 = (D2 - L[1] ** 2 - L[2] ** 2) / (2 * L[1] * L[2])
    if abs(cos3) > 1:
        return []
    out = []
    for q3 in (math.acos(cos3), -math.acos(cos3)):
        q2 = math.atan2(d[1], d[0]) - q1 - math.atan2(L[2] * math.sin(q3), L[1] + L[2] * math.cos(q3))
        q = np.array([q1, q2, q3])
        out.append(np.mod(q + np.pi, 2 * np.pi) - np.pi)
    return out


@pytest.mark.parametrize("L, center", [([0.5, 0.5, 0.5], [1.0, 0.0]), ([0.6, 0.4, 0.3], [0.7, 0.4])])
def test_reference_configuration_is_the_min_norm_reach_of_the_centre(L, center):
    L = np.array(L)
    q_ref = reference_configuration(L, center, 1.0)
    np.testing.assert_allclose(end_effector(L, q_ref), center, atol=1e-12)
    X, _, Je, _ = extended_state(L, q_ref, np.zeros(3), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0),
                                 np.zeros((0, 3)), np.array([1.0, 0.0, 0.1]))
    assert abs(X[2]) < 1e-12
    assert np.linalg.svd(Je[:2], compute_uv=False)[-1] > 0.1
    # brute force over the self-motion manifold through the centre (1-D for n = 3)
    best = min(np.linalg.norm(q) for q1 in np.linspace(-np.pi, np.pi, 20001) for q in _two_link_ik(L, center, q1))
    assert np.linalg.norm(q_ref) <= best + 1e-9
    assert np.linalg.norm(q_ref) >= best - 1e-4


def test_auto_makes_the_h_axis_as_mobile_as_the_slowest_task_axis():
    """The defining identity, checked with the plant's mass matrix of the paper's (uniform-rod) arm."""
    sc = load_scenario("paper", ["criterion.h_scale=auto"])
    c = sc.criterion.h_scale
    assert c == pytest.approx(0.3631, abs=1e-4)
    md = build_models(sc)
    L = md.L
    q_ref = reference_configuration(L, sc.reference.center, sc.criterion.k_q)
    _, _, Je, _ = extended_state(L, q_ref, np.zeros(3), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0),
                                 np.zeros((0, 3)), md.crit)
    A = np.diag(Je @ np.linalg.solve(mass_matrix(md.plant_dyn, q_ref), Je.T))
    assert A[2] == pytest.approx(min(A[0], A[1]), rel=1e-10)
    # unscaled, the h-axis is the fastest axis by far (the cause of the 1 ms divergence)
    mob = axis_mobilities(L, q_ref)
    assert mob[2] > 2.5 * max(mob[:2])


def test_auto_for_four_links():
    """n = 4: two h-rows; the larger h-axis mobility is matched to the slowest task axis."""
    sc = load_scenario("paper", ["criterion.h_scale=auto", "robot.link_lengths=[0.4, 0.4, 0.3, 0.3]",
                                 "robot.link_masses=[0.4, 0.4, 0.3, 0.3]", "robot.link_com=[0.2, 0.2, 0.15, 0.15]",
                                 "robot.link_inertias=[0.0053333333333333, 0.0053333333333333, 0.00225, 0.00225]",
                                 "reference.center=[0.9, 0.2]"])
    md = build_models(sc)
    q_ref = reference_configuration(md.L, sc.reference.center, 1.0)
    X, _, Je, _ = extended_state(md.L, q_ref, np.zeros(4), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0),
                                 np.zeros((0, 4)), md.crit)
    np.testing.assert_allclose(X, [0.9, 0.2, 0.0, 0.0], atol=1e-12)
    A = np.diag(Je @ np.linalg.solve(mass_matrix(md.plant_dyn, q_ref), Je.T))  # rods of density 1
    assert max(A[2:]) == pytest.approx(min(A[:2]), rel=1e-8)


def test_auto_reads_kinematics_and_criterion_only():
    base = load_scenario("paper", ["criterion.h_scale=auto"]).criterion.h_scale
    plant_changes = [
        "robot.link_masses=[3, 0.2, 5]",
        "robot.link_inertias=[0.5, 0.01, 0.2]",
        "robot.link_com=[0.1, 0.4, 0.05]",
        "robot.payload_mass=2.5",
        "robot.viscous_friction=0.5",
        "robot.gravity=0",
        "criterion.k_obstacle=20",
    ]
    for ov in plant_changes:
        assert load_scenario("paper", ["criterion.h_scale=auto", ov]).criterion.h_scale == base, ov
    # h is linear in Omega: c k_q is what counts
    c4 = load_scenario("paper", ["criterion.h_scale=auto", "criterion.k_q=4"]).criterion.h_scale
    assert c4 * 4.0 == pytest.approx(base, rel=1e-12)
    # geometry does count
    other = load_scenario("paper", ["criterion.h_scale=auto", "robot.link_lengths=[0.6, 0.5, 0.3]"])
    assert abs(other.criterion.h_scale - base) > 1e-3
    assert auto_h_scale(np.array([0.5, 0.5, 0.5]), [1.0, 0.0], 1.0) == base


def test_auto_is_resolved_into_the_scenario_file(tmp_path):
    sc = load_scenario("paper-1khz", ["simulation.duration=0.3"])
    c = sc.criterion.h_scale
    assert isinstance(c, float) and f"h_scale = {c!r}" in sc.to_toml()
    p = tmp_path / "resolved.toml"
    p.write_text(sc.to_toml(), encoding="utf-8")
    again = load_scenario(p)
    assert again == sc
    np.testing.assert_array_equal(avsc.simulate(again).data, avsc.simulate(sc).data)


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["criterion.h_scale=0"], 'must be a number > 0 and <= 1e6, or "auto"'),
        (["criterion.h_scale=-2"], "must be a number > 0"),
        (["criterion.h_scale='fast'"], "got 'fast'"),
        (["criterion.h_scale=true"], "criterion.h_scale"),
        (["criterion.h_scale=auto", "criterion.k_q=0"], "needs criterion.k_q > 0"),
        # a reachable path around a centre the arm cannot reach (a path out of reach is refused before)
        (["criterion.h_scale=auto", "robot.link_lengths=[1.0, 0.2, 0.2]", "robot.link_com=[0.5, 0.1, 0.1]",
          "reference.path='circle'", "reference.center=[0, 0]", "reference.amplitude=[1.0, 1.0]"],
         "x = reference.center and h = 0"),
    ],
)
def test_bad_h_scale_names_the_field(overrides, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper", overrides)
    msg = str(info.value)
    assert "\n" not in msg and "criterion.h_scale" in msg and fragment in msg, msg


def test_auto_on_a_non_redundant_arm_is_one():
    # two links and a 2-D task: no h coordinate, so nothing to scale; this used to fail
    # inside numpy ("zero-size array to reduction operation maximum")
    import avsc

    sc = avsc.load_scenario("four-link", ["robot.link_lengths=[0.8, 0.8]", "simulation.duration=0.05"])
    assert sc.criterion.h_scale == 1.0
    assert avsc.simulate(sc).status == "ok"
