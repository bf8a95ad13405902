import dataclasses
import math

import numpy as np
import pytest

from robosurvey.odometry.methods import integrate, wheel_travel
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.simulator import RobotErrors, arc, simulate, spin, straight, wait
from robosurvey.odometry.uncertainty import (
    CHI2_2D_95,
    CovarianceOdometry,
    covariance_matrices,
    ellipse,
    estimate_wheel_noise,
    integrate_with_covariance,
    nees,
    point_covariances,
    pose_covariances,
    simulated_coverage,
)
from robosurvey.robot import robot_from_toml

SPEC = robot_from_toml(
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "40rpm"\ninterval = "50ms"\nencoder = "quadrature"\nwheel_noise = "1e-4m"\n'
)


def _recursion(poses, dl, dr, b, k, p0):
    """The textbook form, P(k+1) = F P F^T + G Q G^T, one 3x3 step at a time."""
    p, out = np.array(p0, dtype=float), [np.array(p0, dtype=float)]
    for i in range(len(dl)):
        (x0, y0, t0), (x1, y1, t1) = poses[i], poses[i + 1]
        c, s = math.cos(0.5 * (t0 + t1)), math.sin(0.5 * (t0 + t1))
        lat = 0.25 * (dl[i] + dr[i]) / b
        f = np.array([[1, 0, -(y1 - y0)], [0, 1, x1 - x0], [0, 0, 1]])
        g = np.array([[c / 2 + lat * s, c / 2 - lat * s], [s / 2 - lat * c, s / 2 + lat * c]])
        g = np.vstack([g, [-1 / b, 1 / b]])
        p = f @ p @ f.T + g @ np.diag([k * abs(dl[i]), k * abs(dr[i])]) @ g.T
        out.append(p)
    return np.array(out)


P0 = np.array([[4e-6, 1e-6, 2e-6], [1e-6, 9e-6, -3e-6], [2e-6, -3e-6, 1e-4]])


def test_prefix_sums_equal_the_recursion():
    rng = np.random.default_rng(3)
    n = 20000  # several blocks of the integrator
    left, right = rng.integers(-20, 60, n), rng.integers(-20, 60, n)
    poses, covs = integrate_with_covariance(left, right, SPEC, pose=(30.0, -20.0, 1.0), initial=P0)
    assert covs.shape == (n + 1, 6)
    dl, dr = wheel_travel(left, right, SPEC)
    ref = _recursion(poses, dl, dr, SPEC.wheel_separation, SPEC.wheel_noise, P0)
    got = covariance_matrices(covs)
    scale = np.abs(ref).max(axis=(1, 2))[:, None, None]
    assert np.max(np.abs(got - ref) / scale) < 1e-12
    # any source of poses: the standalone form equals the fused one
    alone = pose_covariances(poses, dl, dr, SPEC.wheel_separation, SPEC.wheel_noise, initial=P0)
    np.testing.assert_allclose(alone, covs, rtol=1e-12, atol=1e-18)


def test_batch_and_streaming_covariances_agree():
    rng = np.random.default_rng(0)
    left, right = rng.integers(-20, 60, 20000), rng.integers(-20, 60, 20000)  # several blocks
    poses, covs = integrate_with_covariance(left, right, SPEC, pose=(3.0, -2.0, 1.0))
    odo = CovarianceOdometry(SPEC, pose=(3.0, -2.0, 1.0))
    for k, (a, b) in enumerate(zip(left.tolist(), right.tolist(), strict=True), start=1):
        pose, cov = odo.update(a, b)
        if k % 4999 == 0:
            np.testing.assert_allclose(cov, covs[k], rtol=1e-11, atol=1e-18)
    np.testing.assert_allclose(pose, poses[-1], atol=1e-12)
    np.testing.assert_allclose(cov, covs[-1], rtol=1e-11)
    assert np.all(np.linalg.eigvalsh(covariance_matrices(covs[1:])) > -1e-15)  # semi-definite


def _single_channel_with_scrub(n):
    """A single-channel robot with wheel scrub, and n intervals of counts and directions."""
    rng = np.random.default_rng(2)
    counts = rng.integers(0, 40, (n, 2))
    directions = np.where(rng.random((n, 2)) < 0.3, -1, 1)
    return dataclasses.replace(SPEC, encoder="single", scrub=0.05), counts, directions


def test_streaming_single_channel_and_scrub_agree_with_batch():
    spec, counts, directions = _single_channel_with_scrub(3000)
    _, covs = integrate_with_covariance(counts[:, 0], counts[:, 1], spec, directions=directions)
    odo = CovarianceOdometry(spec)
    for (a, b), (sa, sb) in zip(counts.tolist(), directions.tolist(), strict=True):
        _, cov = odo.update(a, b, directions=(sa, sb))
    np.testing.assert_allclose(cov, covs[-1], rtol=1e-9)


def test_straight_line_by_hand():
    # n intervals of d on both wheels along x. A wheel's error e in interval j moves the end by
    # e / 2 along x and turns the rest of the path by -/+ e / b about the interval's midpoint
    # m_j, so the end moves by (L - m_j) e / b sideways: var(x) = n k d / 2,
    # var(y) = sum 2 k d (L - m_j)^2 / b^2, cov(y, theta) = sum 2 k d (L - m_j) / b^2,
    # var(theta) = 2 n k d / b^2, the rest 0.
    n, d, k, b = 100, 0.01, 1e-4, 0.2
    poses = np.column_stack([np.arange(n + 1) * d, np.zeros(n + 1), np.zeros(n + 1)])
    cov = pose_covariances(poses, np.full(n, d), np.full(n, d), b, k)[-1]
    lever = n * d - (np.arange(n) + 0.5) * d
    xx, xy, xt, yy, yt, tt = cov
    assert xx == pytest.approx(n * k * d / 2, rel=1e-12)
    assert yy == pytest.approx(np.sum(2 * k * d * lever**2) / b**2, rel=1e-12)
    assert yt == pytest.approx(np.sum(2 * k * d * lever) / b**2, rel=1e-12)
    assert tt == pytest.approx(2 * n * k * d / b**2, rel=1e-12)
    assert abs(xy) < 1e-18 and abs(xt) < 1e-18


def test_start_covariance_is_carried_by_the_path():
    # no wheel noise: P(N) = A P0 A^T, A = [[1, 0, -dy], [0, 1, dx], [0, 0, 1]]
    left, right = [30] * 50 + [10] * 50, [30] * 50 + [40] * 50
    poses, covs = integrate_with_covariance(left, right, SPEC, wheel_noise=0.0, initial=P0)
    dx, dy = poses[-1, :2] - poses[0, :2]
    a = np.array([[1, 0, -dy], [0, 1, dx], [0, 0, 1]])
    np.testing.assert_allclose(covariance_matrices(covs[-1]), a @ P0 @ a.T, rtol=1e-12)
    np.testing.assert_allclose(covariance_matrices(covs[0]), P0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"wheel_noise": -1e-5}, "wheel_noise must be a finite length >= 0"),
        ({"wheel_noise": math.nan}, "wheel_noise must be a finite length >= 0"),
        ({"initial": np.eye(2)}, r"initial covariance must be \(3, 3\)"),
    ],
)
def test_bad_noise_and_start_covariance_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        integrate_with_covariance([1, 2], [2, 1], SPEC, **kwargs)
    with pytest.raises(ValueError, match=message):
        CovarianceOdometry(SPEC, **kwargs)


def test_ellipse_and_nees():
    e = ellipse(np.diag([4.0, 1.0]), 0.95)
    assert e.major == pytest.approx(2 * math.sqrt(CHI2_2D_95)) and e.minor == pytest.approx(
        math.sqrt(CHI2_2D_95)
    )
    assert ellipse([4.0, 0.0, 0.0, 1.0, 0.0, 0.0]) == e  # compact form
    turned = ellipse([2.5, 1.5, 0.0, 2.5, 0.0, 0.0])  # major axis along (1, 1)
    assert abs(math.remainder(turned.angle - math.pi / 4, math.pi)) < 1e-12
    assert turned.major == pytest.approx(e.major)
    assert nees(np.array([[2.0, 0.0]]), np.array([np.diag([4.0, 1.0])]))[0] == pytest.approx(1.0)
    assert nees([[0.0, 1.0]], [[4.0, 0.0, 0.0, 1.0, 0.0, 0.0]])[0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="compact"):
        nees([[0.0, 1.0]], [[1.0, 2.0]])


def _path():
    t = SPEC.interval
    return [
        straight(SPEC, 1.0),
        wait(t),
        arc(SPEC, 0.5, 2.5),
        wait(t),
        spin(SPEC, -1.5),
        straight(SPEC, 0.8),
    ]


def test_95_percent_ellipses_hold_95_percent_of_simulated_ends():
    # fine encoder so that quantisation is negligible beside the simulated wheel noise; a
    # heading spread of about 2 degrees at the end (at SPEC's 10x larger noise, 7 degrees, the
    # linearisation shows: about 93 % are held)
    fine = dataclasses.replace(SPEC, resolution=SPEC.resolution / 50, wheel_noise=1e-5)
    result = simulated_coverage(_path(), fine, trials=2000, rng=11)
    se = math.sqrt(0.95 * 0.05 / 2000)
    assert result.standard_error == pytest.approx(se)
    assert abs(result.fraction - 0.95) < 4 * se and result.consistent  # 4 binomial sigma
    # and the rule can fail: a covariance 3x too small holds far fewer
    small = simulated_coverage(_path(), fine, trials=2000, assumed_noise=fine.wheel_noise / 3)
    assert small.fraction < 0.95 - 4 * se and not small.consistent


def test_wheel_noise_estimated_from_repeated_runs():
    fine = dataclasses.replace(SPEC, resolution=SPEC.resolution / 50)
    errors = RobotErrors(wheel_noise=4e-5)
    rng = np.random.default_rng(5)
    runs = [
        dataclasses.replace(
            TruthRun.from_simulation(
                simulate(_path(), fine, errors=errors, rng=rng), fine, f"r{i}"
            ),
            data_set=f"set{i % 20}",
        )
        for i in range(200)
    ]
    k = estimate_wheel_noise(runs, fine)
    assert k == pytest.approx(4e-5, rel=0.25)
    with pytest.raises(ValueError, match="a path driven at least 2 times"):
        estimate_wheel_noise(runs[:1], fine)


def test_a_carried_point_turns_with_the_heading_error():
    # heading variance s2 only: a point 2 m ahead moves sideways by 2 dtheta, var 4 s2
    s2 = 1e-4
    p = point_covariances([[0, 0, 0, 0, 0, s2]], [[2.0, 0.0]])[0]
    np.testing.assert_allclose(p, [[0, 0], [0, 4 * s2]], atol=1e-18)
    # and adds to the position's own: cov(x, theta) couples them
    p = point_covariances([[1e-4, 0, 0, 1e-4, 2e-5, s2]], [[2.0, 0.0]])[0]
    np.testing.assert_allclose(p, [[1e-4, 0], [0, 1e-4 + 2 * 2 * 2e-5 + 4 * s2]], atol=1e-18)


def test_nees_of_a_singular_covariance():
    zero = np.zeros((2, 6))
    np.testing.assert_array_equal(nees([[0.0, 0.0], [1e-9, 0.0]], zero), [0.0, math.inf])


# the calibration's own error: relative errors of (left wheel, right wheel, wheelbase)
C_PARAMS = np.array([[4e-6, 3e-6, 1e-6], [3e-6, 5e-6, -2e-6], [1e-6, -2e-6, 9e-6]])


def _perturbed(spec, j, e):
    names = ("left_scale", "right_scale", "wheel_separation")
    return dataclasses.replace(spec, **{names[j]: getattr(spec, names[j]) * (1 + e)})


@pytest.mark.parametrize("scrub", [0.0, 0.03])
def test_systematic_term_equals_finite_differences_of_the_odometry(scrub):
    # independent method: d pose_N / d parameter by central differences of the integrator with
    # the spec's wheels and wheelbase scaled, then J C J^T; several blocks of the integrator
    spec = dataclasses.replace(SPEC, scrub=scrub)
    rng = np.random.default_rng(3)
    n = 20000
    left, right = rng.integers(-20, 60, n), rng.integers(-20, 60, n)
    pose = (3.0, -2.0, 1.0)
    _, covs = integrate_with_covariance(
        left, right, spec, pose=pose, wheel_noise=0.0, parameter_covariance=C_PARAMS
    )
    h = 1e-6
    jac = np.stack(
        [
            (
                integrate(left, right, _perturbed(spec, j, h), pose=pose)
                - integrate(left, right, _perturbed(spec, j, -h), pose=pose)
            )
            / (2 * h)
            for j in range(3)
        ],
        axis=-1,
    )
    ref = jac @ C_PARAMS @ jac.transpose(0, 2, 1)
    got = covariance_matrices(covs)
    scale = np.abs(ref[1:]).max(axis=(1, 2))[:, None, None]
    error = np.max(np.abs(got[1:] - ref[1:]) / scale)
    # rigid: first order exact (the differences' own error is ~1e-9); with scrub the wheels'
    # sensitivities are the rigid robot's on the effective travels: off by 1.4 x the scrub
    # constant on these random counts (mostly turning)
    assert error < (1e-7 if scrub == 0 else 2 * scrub)
    assert np.all(got[0] == 0)


def test_systematic_term_adds_to_the_random_one_batch_and_streaming_agree():
    spec, counts, directions = _single_channel_with_scrub(20000)
    kw = {"directions": directions, "pose": (1.0, 2.0, -0.5)}
    _, both = integrate_with_covariance(
        counts[:, 0], counts[:, 1], spec, parameter_covariance=C_PARAMS, **kw
    )
    _, random = integrate_with_covariance(counts[:, 0], counts[:, 1], spec, **kw)
    _, systematic = integrate_with_covariance(
        counts[:, 0], counts[:, 1], spec, wheel_noise=0.0, parameter_covariance=C_PARAMS, **kw
    )
    np.testing.assert_allclose(both, random + systematic, rtol=1e-12, atol=1e-20)
    assert np.all(systematic[1:, [0, 3, 5]] > 0)
    # the standalone form from any poses and travels (rigid: the travels are the spec's)
    unscrubbed = dataclasses.replace(spec, scrub=0.0)
    p0, s0 = integrate_with_covariance(
        counts[:, 0],
        counts[:, 1],
        unscrubbed,
        wheel_noise=0.0,
        parameter_covariance=C_PARAMS,
        **kw,
    )
    alone = pose_covariances(
        p0,
        *wheel_travel(counts[:, 0], counts[:, 1], unscrubbed, directions=directions),
        spec.wheel_separation,
        0.0,
        parameter_covariance=C_PARAMS,
    )
    # to rounding (the travels in metres against counts times metres per pulse)
    np.testing.assert_allclose(alone, s0, rtol=1e-12, atol=1e-12 * np.abs(s0).max())
    odo = CovarianceOdometry(spec, pose=kw["pose"], parameter_covariance=C_PARAMS)
    for k, ((a, b), (sa, sb)) in enumerate(
        zip(counts.tolist(), directions.tolist(), strict=True), start=1
    ):
        _, cov = odo.update(a, b, directions=(sa, sb))
        if k % 4999 == 0:
            np.testing.assert_allclose(cov, both[k], rtol=1e-10, atol=1e-18)
    np.testing.assert_allclose(cov, both[-1], rtol=1e-10)


def test_systematic_term_on_a_straight_line_by_hand():
    # n intervals of d on both wheels along x, length L = n d: a relative error e of the left
    # wheel moves the end by e L / 2 along x and turns the path by -e d / b per interval about
    # its midpoint, so y moves by -e sum d (L - m_j) / b = -e L^2 / (2 b) and theta by -e L / b;
    # the right wheel the mirror image; the wheelbase does nothing (no turn).
    n, d, b = 100, 0.01, 0.2
    length = n * d
    poses = np.column_stack([np.arange(n + 1) * d, np.zeros(n + 1), np.zeros(n + 1)])
    var_l, var_r = 4e-6, 1e-6
    cov = pose_covariances(
        poses,
        np.full(n, d),
        np.full(n, d),
        b,
        0.0,
        parameter_covariance=np.diag([var_l, var_r, 9.0]),
    )[-1]
    jl = np.array([length / 2, -(length**2) / (2 * b), -length / b])
    jr = np.array([length / 2, length**2 / (2 * b), length / b])
    ref = var_l * np.outer(jl, jl) + var_r * np.outer(jr, jr)
    np.testing.assert_allclose(covariance_matrices(cov), ref, rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize(
    ("covariance", "message"),
    [
        (np.eye(2), r"symmetric \(3, 3\)"),
        ([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "parameter_covariance must be symm"),
        # 3 % asymmetric at the calibration covariance's size (an absolute tolerance of 1e-8
        # would take it): the one rule is relative
        ([[4e-7, 3e-7, 0], [3e-7 + 9e-9, 5e-7, 0], [0, 0, 9e-7]], "must be symmetric"),
        (np.diag([1.0, -1.0, 1.0]), "positive semi-definite"),
        (np.diag([1e-6, -1e-14, 1e-6]), "positive semi-definite"),
        (np.full((3, 3), math.nan), "parameter_covariance must be finite"),
        ([[1.0, 0.0], [0.0]], "parameter_covariance must be a square matrix"),
    ],
)
def test_bad_parameter_covariance_named(covariance, message):
    with pytest.raises(ValueError, match=message):
        integrate_with_covariance([1, 2], [2, 1], SPEC, parameter_covariance=covariance)
    with pytest.raises(ValueError, match=message):
        CovarianceOdometry(SPEC, parameter_covariance=covariance)


def _stated_parameter_covariance():
    # of the size the report estimates for the OptiOdom robot from its leave-one-set-out
    # calibrations: relative sd 0.4 % per wheel, 0.7 % for the wheelbase, the wheels correlated
    sd = np.array([0.004, 0.004, 0.007])
    corr = np.array([[1.0, 0.99, 0.65], [0.99, 1.0, 0.6], [0.65, 0.6, 1.0]])
    return corr * np.outer(sd, sd)


def test_ellipses_with_the_systematic_term_hold_when_the_robot_differs_from_its_spec():
    # each simulated robot's wheels and wheelbase drawn from the stated covariance, the wheel
    # noise as before: the systematic term brings the ellipses back to 95 %; the random model
    # alone, on the same draws, holds far fewer
    fine = dataclasses.replace(SPEC, resolution=SPEC.resolution / 50, wheel_noise=1e-5)
    c = _stated_parameter_covariance()
    se = math.sqrt(0.95 * 0.05 / 2000)
    both = simulated_coverage(_path(), fine, trials=2000, parameter_covariance=c, rng=12)
    assert abs(both.fraction - 0.95) < 4 * se and both.verdict == "ellipses hold"
    random = simulated_coverage(
        _path(),
        fine,
        trials=2000,
        parameter_covariance=c,
        assumed_parameter_covariance=np.zeros((3, 3)),
        rng=12,
    )
    assert random.fraction < 0.93 and random.verdict == "ellipses do not hold"
    # without parameter errors the term is not needed: the random model holds (the test above)


def test_coverage_rule_both_ways():
    from robosurvey.odometry.uncertainty import EllipseCoverage

    assert EllipseCoverage(inside=95, trials=100).consistent  # se 2.2 %
    assert EllipseCoverage(inside=89, trials=100).consistent  # 2.75 se below
    assert not EllipseCoverage(inside=88, trials=100).consistent
    assert EllipseCoverage(inside=88, trials=100).verdict == "ellipses do not hold"
    with pytest.raises(ValueError, match="0 <= inside <= trials"):
        EllipseCoverage(inside=3, trials=2)


def test_the_spec_states_the_calibration_covariance():
    c = _stated_parameter_covariance()
    spec = dataclasses.replace(SPEC, calibration_covariance=tuple(map(tuple, c.tolist())))
    left, right = [30] * 50 + [10] * 50, [30] * 50 + [40] * 50
    _, given = integrate_with_covariance(left, right, SPEC, parameter_covariance=c)
    _, stated = integrate_with_covariance(left, right, spec)
    _, random = integrate_with_covariance(left, right, SPEC)
    _, off = integrate_with_covariance(left, right, spec, parameter_covariance=np.zeros((3, 3)))
    np.testing.assert_array_equal(stated, given)
    np.testing.assert_array_equal(off, random)
    assert np.all(stated[-1, [0, 3, 5]] > random[-1, [0, 3, 5]])
    odo = CovarianceOdometry(spec)
    for a, b in zip(left, right, strict=True):
        _, cov = odo.update(a, b)
    np.testing.assert_allclose(cov, stated[-1], rtol=1e-10)


PINNED_AT = (1, 8191, 8192, 8193, 16385, 20000)  # across the integrator's blocks of 8192
PINNED = {
    "plain": (
        [
            4.010097210466957e-06,
            1.010769362013278e-06,
            1.9467099389368135e-06,
            9.021979500099921e-06,
            -3.1899171871438803e-06,
            0.0001028306684378741,
        ],
        [
            6.22978003791091,
            -1.3958329856617007,
            -0.6712688593359317,
            0.3785110768818181,
            0.16779434996835332,
            0.09620119346582609,
        ],
        [
            6.235054148329289,
            -1.3970363057820747,
            -0.6716467480326336,
            0.3787833284004532,
            0.16787216787496123,
            0.0962212440339277,
        ],
        [
            6.2383342743084995,
            -1.3978089278112273,
            -0.6718819499211212,
            0.3789647704068344,
            0.1679229081417844,
            0.09623374615286165,
        ],
        [
            25.432788489668123,
            -18.715481237778825,
            -1.7490205536061567,
            16.165592760752876,
            1.635883298827424,
            0.1915414088999362,
        ],
        [
            37.439311674730384,
            -36.18620283210493,
            -2.382148885410805,
            39.798991539079424,
            2.7780516983536367,
            0.23441518483804943,
        ],
    ),
    "scrub": (
        [
            4.010100260111118e-06,
            1.0107708104287964e-06,
            1.9499780858064994e-06,
            9.02197655039479e-06,
            -3.184785524581579e-06,
            0.0001028306684378741,
        ],
        [
            6.189801646529654,
            -1.447800536560389,
            -0.6638785342150019,
            0.3975255437286179,
            0.17164318502150866,
            0.09482259053971374,
        ],
        [
            6.1950034944951105,
            -1.449044451474597,
            -0.664249997400523,
            0.3978212550960293,
            0.17172464225943335,
            0.09484264110781536,
        ],
        [
            6.198238511861038,
            -1.4498410590203274,
            -0.6644811936411668,
            0.3980170618615657,
            0.1717775169451732,
            0.0948551432267493,
        ],
        [
            26.42145102339876,
            -19.101760980891775,
            -1.785203552453597,
            15.94960924036558,
            1.61154744602064,
            0.1888038941658513,
        ],
        [
            39.292072310301876,
            -36.973553880559564,
            -2.4386208156975764,
            39.10071186420811,
            2.732188869983869,
            0.23107458046733992,
        ],
    ),
    "systematic": (
        [
            4.010098695677272e-06,
            1.0107716834810239e-06,
            1.9467122978411803e-06,
            9.021983128794429e-06,
            -3.189913707651815e-06,
            0.00010283106729146796,
        ],
        [
            6.329772878948259,
            -1.4177235003617141,
            -0.6851648921108807,
            0.38690693560558087,
            0.1709468370583213,
            0.09813963134669992,
        ],
        [
            6.33515625401432,
            -1.418950088277315,
            -0.6855509053330044,
            0.38718605031146736,
            0.17102661192031424,
            0.09815990303178218,
        ],
        [
            6.338504376150768,
            -1.4197374774874454,
            -0.6857698903267798,
            0.38737189565748453,
            0.17107565119005694,
            0.09816716531669091,
        ],
        [
            26.075465425750128,
            -19.279721354737386,
            -1.817154870561685,
            16.68333489499219,
            1.696662750584142,
            0.19880794262775378,
        ],
        [
            38.613182118899886,
            -37.48922149047818,
            -2.495381445534308,
            41.286332156837126,
            2.905208457418614,
            0.24539037257809165,
        ],
    ),
}
"""Compact covariances of the run of :func:`test_covariances_equal_the_pinned_ones` at
``PINNED_AT``, as computed at commit 997847f: any rewrite of the propagator for speed keeps
them to rounding."""


@pytest.mark.parametrize("case", sorted(PINNED))
def test_covariances_equal_the_pinned_ones(case):
    rng = np.random.default_rng(11)
    left, right = rng.integers(-20, 60, 20000), rng.integers(-20, 60, 20000)
    spec = dataclasses.replace(SPEC, scrub=0.05) if case == "scrub" else SPEC
    systematic = np.array([[1.0, 0.99, 0.65], [0.99, 1.0, 0.6], [0.65, 0.6, 1.0]]) * np.outer(
        [0.004, 0.004, 0.007], [0.004, 0.004, 0.007]
    )
    _, covs = integrate_with_covariance(
        left,
        right,
        spec,
        pose=(30.0, -20.0, 1.0),
        initial=P0,
        parameter_covariance=systematic if case == "systematic" else None,
    )
    pinned = np.array(PINNED[case])
    scale = np.abs(pinned).max(axis=1, keepdims=True)  # each pose's largest entry
    assert np.max(np.abs(covs[list(PINNED_AT)] - pinned) / scale) < 1e-12
