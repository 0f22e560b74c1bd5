"""The gait EKF: consistency on its own model (NEES/NIS), tracking, convergence, twins and bad input."""

import numpy as np
import pytest
from scipy import integrate, stats

from snake_gym.estimation.ekf import DEFAULT_SIGMA, GaitEKF
from snake_gym.estimation.synthetic import rolling_helix
from snake_gym.gait import HelixGait, wrap_angle

GAIT = HelixGait(16)
DT = 0.05  # 20 Hz feedback, as the paper's robot
SMALL_P0 = np.diag(np.square([0.05, 0.02, 0.01, 0.1, 0.05, 0.01]))


def run_model_monte_carlo(seed, n_runs=40, n_steps=100, true_sigma=DEFAULT_SIGMA, filter_sigma=DEFAULT_SIGMA):
    """Truth drawn from the filter's own process and measurement model; returns NEES and NIS, (runs, steps)."""
    rng = np.random.default_rng(seed)
    x_mean = np.array([0.0, 1.2, 0.3, 1.0, 0.0, 0.0])
    nees, nis = np.empty((n_runs, n_steps)), np.empty((n_runs, n_steps))
    for r in range(n_runs):
        ekf = GaitEKF(GAIT, sigma=filter_sigma)
        x = rng.multivariate_normal(x_mean, SMALL_P0)
        ekf.reset(x_mean[:3], x_mean[3:], SMALL_P0)
        for k in range(n_steps):
            dt = DT * rng.uniform(0.9, 1.1)
            F, Q = ekf.transition(dt)
            x = F @ x + rng.multivariate_normal(np.zeros(6), Q)
            z = GAIT.angles(x[:3]) + np.sqrt(true_sigma) * rng.standard_normal(GAIT.n_joints)
            est = ekf.step(z, dt)
            err = x - est.state
            nees[r, k] = err @ np.linalg.solve(est.cov, err)
            nis[r, k] = est.nis
    return nees, nis


def band(dof_total, n_runs, p=0.99):
    lo, hi = stats.chi2.ppf([(1 - p) / 2, (1 + p) / 2], dof_total)
    return lo / n_runs, hi / n_runs


@pytest.fixture(scope="module")
def consistent_run():
    return run_model_monte_carlo(seed=1)


def fraction_in_band(values, dof):
    """Fraction of time steps whose mean over runs (values: runs x steps) lies in the 99% chi-square band."""
    lo, hi = band(dof * values.shape[0], values.shape[0])
    mean = values.mean(axis=0)
    return np.mean((mean > lo) & (mean < hi))


def test_nees_inside_chi_square_band(consistent_run):
    nees, _ = consistent_run
    inside = fraction_in_band(nees, 6)
    assert inside >= 0.9, f"ANEES inside the 99% band on {inside:.0%} of steps"
    lo_all, hi_all = band(6 * nees.size, nees.size)
    assert lo_all < nees.mean() < hi_all


def test_nis_inside_chi_square_band(consistent_run):
    _, nis = consistent_run
    inside = fraction_in_band(nis, 16)
    assert inside >= 0.9, f"ANIS inside the 99% band on {inside:.0%} of steps"


@pytest.mark.parametrize("true_over_filter", [4.0, 0.25])
def test_mis_scaled_R_pushes_nis_out_of_band(true_over_filter):
    # The encoder noise is 4x (or 1/4 of) the variance the filter assumes.
    _, nis = run_model_monte_carlo(seed=2, n_runs=20, n_steps=40, true_sigma=DEFAULT_SIGMA * true_over_filter)
    inside = fraction_in_band(nis, 16)
    assert inside < 0.1, f"mis-scaled R still left ANIS in band on {inside:.0%} of steps"


def textbook_update(x, P, theta, sigma, min_amplitude):
    """The EKF update written out in joint space (n x n innovation covariance), as eq. 13-16 read."""
    h, J = GAIT.angles(x[:3]), GAIT.jacobian(x[:3])
    H = np.hstack([J, np.zeros_like(J)])
    S = H @ P @ H.T + sigma * np.eye(GAIT.n_joints)
    K = P @ H.T @ np.linalg.inv(S)
    y = theta - h
    nis = y @ np.linalg.inv(S) @ y
    if abs(x[1]) < min_amplitude:
        K[[0, 2, 3, 5]] = 0.0
    IKH = np.eye(6) - K @ H
    return x + K @ y, IKH @ P @ IKH.T + sigma * K @ K.T, nis


@pytest.mark.parametrize("amplitude", [1.2, 0.5, 0.02])  # the last is under the gate's 0.05 rad
def test_update_equals_the_textbook_joint_space_update(amplitude):
    """The filter computes its update in the parameters' 3-space; it must equal the n x n form."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        x = np.array([rng.uniform(-3, 3), amplitude, rng.uniform(0.05, 0.6), *rng.normal(0, 0.5, 3)])
        L = rng.normal(0, 0.05, (6, 6))
        P = L @ L.T + np.diag(rng.uniform(1e-6, 1e-2, 6))
        theta = GAIT.angles(x[:3] + rng.normal(0, 0.02, 3)) + rng.normal(0, 0.01, GAIT.n_joints)
        ekf = GaitEKF(GAIT)
        x_new, P_new, nis, _ = ekf._updated(x, P, theta)
        x_ref, P_ref, nis_ref = textbook_update(x, P, theta, ekf.sigma, ekf.min_amplitude)
        np.testing.assert_allclose(x_new, x_ref, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(P_new, P_ref, rtol=1e-7, atol=1e-13)
        assert nis == pytest.approx(nis_ref, rel=1e-8)


def test_process_noise_is_the_integral_of_eq_11():
    ekf = GaitEKF(GAIT, lam=1.0, psi=(0.3, 0.02, 0.004))
    dt = 0.037
    _, Q = ekf.transition(dt)
    psi = np.diag(np.r_[np.zeros(3), ekf.psi])

    def integrand(tau, i, j):
        F = np.eye(6)
        F[:3, 3:] = tau * np.eye(3)
        return (F @ psi @ F.T)[i, j]

    expected = np.array([[integrate.quad(integrand, 0, dt, args=(i, j))[0] for j in range(6)] for i in range(6)])
    np.testing.assert_allclose(Q, expected, rtol=1e-10, atol=1e-16)
    F, _ = GaitEKF(GAIT, lam=0.95).transition(dt)
    np.testing.assert_allclose(F[3:, 3:], 0.95 * np.eye(3))
    np.testing.assert_allclose(F[:3, 3:], dt * np.eye(3))


def track(log, ekf, alpha0, alpha_dot0):
    ekf.reset(alpha0, alpha_dot0)
    t_prev, out = 0.0, []
    for t, theta in zip(log.t, log.theta):
        out.append(ekf.step(theta, t - t_prev).alpha)
        t_prev = t
    return np.array(out)


def test_tracks_rolling_narrowing_truth_with_small_phase_lag():
    log = rolling_helix(GAIT, np.random.default_rng(3))  # phi rate 1 rad/s, A 1.1 -> 1.35 around t = 10 s
    est = track(log, GaitEKF(GAIT), [0.0, 1.1, 0.3], [1.0, 0.0, 0.0])
    settled = log.t > 3.0
    lag = np.mean(wrap_angle(log.alpha[settled, 0] - est[settled, 0]))
    # A fifth of the paper's phase offset read in radians (0.05 rad), the smaller of its two readings.
    assert abs(lag) < 0.2 * 0.05
    assert np.abs(est[settled, 1] - log.alpha[settled, 1]).max() < 0.02  # through the amplitude change
    assert np.sqrt(np.mean((est[settled, 2] - log.alpha[settled, 2]) ** 2)) < 0.005


def test_small_process_noise_makes_the_phase_lag():
    # The lag is real and set by psi_phi (method.md section 3): a filter that barely lets the rate move lags.
    log = rolling_helix(GAIT, np.random.default_rng(3))
    est = track(log, GaitEKF(GAIT, psi=(1e-4, 1e-2, 1e-3)), [0.0, 1.1, 0.3], [1.0, 0.0, 0.0])
    settled = log.t > 3.0
    assert np.mean(wrap_angle(log.alpha[settled, 0] - est[settled, 0])) > 0.05


def test_converges_within_2s_from_commanded_gait():
    # The world holds the robot off its command: looser, behind in phase, rolling slower, slightly other nu.
    failures = []
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        truth_amp, truth_nu = rng.uniform(0.95, 1.15), rng.uniform(0.28, 0.34)
        truth_phi0, truth_rate = rng.uniform(-0.5, 0.0), rng.uniform(0.6, 1.0)
        log = rolling_helix(GAIT, rng, duration_s=4.0, phi0=truth_phi0, phi_rate=truth_rate,
                            amplitude_start=truth_amp, amplitude_end=truth_amp, nu=truth_nu)
        commanded = [0.0, 1.25, 0.3]
        est = track(log, GaitEKF(GAIT), commanded, [1.0, 0.0, 0.0])
        after = log.t >= 2.0
        err = np.abs(est[after] - log.alpha[after])
        err[:, 0] = np.abs(wrap_angle(est[after, 0] - log.alpha[after, 0]))
        if not (err[:, 0].max() < 0.03 and err[:, 1].max() < 0.01 and err[:, 2].max() < 0.005):
            failures.append((seed, err.max(axis=0)))
    assert not failures, failures


def test_estimate_stays_off_the_amplitude_twin():
    # Start at a small amplitude half a cycle out of phase: the unconstrained update drives A negative, i.e. to
    # (phi + pi, -A, nu); the filter must report the canonical twin with A > 0 instead, and say so.
    rng = np.random.default_rng(5)
    truth = np.array([np.pi, 0.4, 0.3])
    ekf = GaitEKF(GAIT)
    ekf.reset([0.0, 0.1, 0.3], P0=np.diag(np.square([0.2, 0.5, 0.05, 0.5, 0.5, 0.05])))
    amps, mapped = [], []
    for _ in range(40):
        est = ekf.step(GAIT.angles(truth) + 0.01 * rng.standard_normal(16), DT)
        amps.append(est.alpha[1])
        mapped.append(est.twin_mapped)
        assert abs(est.alpha[2]) < np.pi / 2
    assert any(mapped)
    assert min(amps) > 0
    assert est.alpha[1] == pytest.approx(0.4, abs=0.01)
    assert abs(wrap_angle(est.alpha[0] - np.pi)) < 0.05
    assert np.abs(GAIT.angles(est.alpha) - GAIT.angles(truth)).max() < 0.02


def test_estimate_stays_off_the_reflection_twin():
    # The filter starts near nu = pi/2 with its nu rate carrying the prediction across; measurements come from
    # raw parameters beyond pi/2.  The reflection (pi - phi, A, pi - nu) must bring it back, rates reversed.
    rng = np.random.default_rng(6)
    raw_truth = np.array([0.7, 1.0, 1.62])
    truth = np.array([np.pi - 0.7, 1.0, np.pi - 1.62])  # its canonical twin
    np.testing.assert_allclose(GAIT.angles(truth), GAIT.angles(raw_truth), atol=1e-12)
    ekf = GaitEKF(GAIT)
    ekf.reset([0.7, 1.0, 1.56], [0.0, 0.0, 1.2], P0=np.diag(np.square([0.05, 0.05, 0.02, 0.1, 0.1, 0.5])))
    mapped = []
    for _ in range(60):
        est = ekf.step(GAIT.angles(raw_truth) + 0.01 * rng.standard_normal(16), DT)
        mapped.append(est.twin_mapped)
        assert abs(est.alpha[2]) <= np.pi / 2 and est.alpha[1] > 0
        np.linalg.cholesky(est.cov)
    assert mapped[0], "the first prediction crosses nu = pi/2 and must be mapped back"
    assert abs(wrap_angle(est.alpha[0] - truth[0])) < 0.02
    assert est.alpha[1] == pytest.approx(truth[1], abs=0.01)
    assert est.alpha[2] == pytest.approx(truth[2], abs=0.005)


@pytest.mark.parametrize("alpha0, match", [([0.0, -1.2, 0.3], "amplitude A must be > 0"),
                                           ([0.0, 0.0, 0.3], "amplitude A must be > 0"),
                                           ([0.0, 1.2, 1.6], r"\|nu\| < pi/2"),
                                           ([0.0, 1.2, -np.pi / 2], r"\|nu\| < pi/2")])
def test_twin_initial_states_are_rejected(alpha0, match):
    with pytest.raises(ValueError, match=match):
        GaitEKF(GAIT).reset(alpha0)


def test_straight_robot_keeps_the_filter_finite():
    # A = 0 leaves phi and nu unobservable: their update is gated, the covariance stays positive definite.
    rng = np.random.default_rng(7)
    ekf = GaitEKF(GAIT)
    ekf.reset([0.0, 0.3, 0.3])
    for _ in range(200):
        est = ekf.step(0.01 * rng.standard_normal(16), DT)
    assert np.all(np.isfinite(est.state)) and est.alpha[1] < 0.05
    assert np.all(np.linalg.eigvalsh(est.cov) > 0)
    assert abs(est.alpha[2]) < np.pi / 2


def test_phi_and_nu_are_not_updated_below_min_amplitude():
    theta = GAIT.angles([0.5, 0.3, 0.4])
    for amp0, gated in ((0.02, True), (0.2, False)):
        ekf = GaitEKF(GAIT, min_amplitude=0.05)
        before = ekf.reset([0.0, amp0, 0.3], [0.1, 0.0, 0.01])
        after = ekf.update(theta)
        assert after.alpha[1] != before.alpha[1]  # A is always updated
        if gated:  # neither phi, nu nor their rates move
            np.testing.assert_array_equal(after.state[[0, 2, 3, 5]], before.state[[0, 2, 3, 5]])
        else:
            assert np.all(after.alpha[[0, 2]] != before.alpha[[0, 2]])
    # The gate looks at |A|: a prediction carried to A = -0.3 is as observable as +0.3 and is updated.
    ekf = GaitEKF(GAIT, min_amplitude=0.05)
    ekf.reset([0.0, 0.2, 0.3], [0.5, -10.0, 0.0])  # A_dot drives the predicted A to 0.2 - 0.5 = -0.3
    est = ekf.step(GAIT.angles([np.pi + 0.1, 0.3, 0.3]), DT)
    assert est.twin_mapped  # mapped back to A > 0 ...
    assert est.alpha[1] == pytest.approx(0.3, abs=0.05)  # ... and fitted, phi included
    assert abs(wrap_angle(est.alpha[0] - (np.pi + 0.1))) < 0.1


def test_covariance_symmetric_positive_definite_over_a_long_run():
    log = rolling_helix(GAIT, np.random.default_rng(8), duration_s=60.0)
    ekf = GaitEKF(GAIT)
    ekf.reset([0.0, 1.1, 0.3], [1.0, 0.0, 0.0])
    t_prev = 0.0
    for t, theta in zip(log.t, log.theta):
        est = ekf.step(theta, t - t_prev)
        t_prev = t
    np.testing.assert_array_equal(est.cov, est.cov.T)
    assert np.linalg.eigvalsh(est.cov).min() > 0
    assert est.alpha[0] > 50  # phi is kept unwrapped: about 60 rad after 60 s at 1 rad/s


def _bad_calls():
    good = np.zeros(16)
    nan = good.copy()
    nan[3] = np.nan
    inf = good.copy()
    inf[0] = np.inf
    not_pd = np.eye(6)
    not_pd[0, 0] = -1.0
    return [
        ("step", (np.zeros(15), DT), "theta_measured must have shape \\(16,\\)"),
        ("step", (nan, DT), "theta_measured has non-finite entries at indices \\[3\\]"),
        ("step", (inf, DT), "theta_measured has non-finite entries at indices \\[0\\]"),
        ("step", (np.zeros(15), DT, np.ones(16, dtype=bool)), "theta_measured must have shape \\(16,\\)"),
        ("step", (good, DT, np.zeros(16, dtype=bool)), "use leaves out every joint: with no measurement, call "
                                                        "predict\\(dt\\) instead"),
        ("step", (good, 0.0), "dt must be a positive"),
        ("step", (good, -0.05), "dt must be a positive"),
        ("step", (good, np.nan), "dt must be a positive"),
        ("predict", (0.0,), "dt must be a positive"),
        ("update", (np.zeros((16, 1)),), "shape \\(16,\\)"),
        ("reset", ([0.0, 1.2, 0.3], None, np.full((6, 6), np.nan)), "P0 has non-finite"),
        ("reset", ([0.0, 1.2, 0.3], None, not_pd), "P0 is not positive definite"),
        ("reset", ([0.0, 1.2, 0.3], None, np.eye(5)), "P0 must have shape"),
        ("reset", ([0.0, np.nan, 0.3],), "alpha0 has non-finite"),
        ("reset", ([0.0, 1.2, 0.3], [np.inf, 0, 0]), "alpha_dot0 has non-finite"),
    ]


@pytest.mark.parametrize("method, args, match", _bad_calls())
def test_bad_input_is_a_clear_error_and_leaves_state_unchanged(method, args, match):
    ekf = GaitEKF(GAIT)
    ekf.reset([0.0, 1.2, 0.3], [1.0, 0.0, 0.0])
    ekf.step(GAIT.angles([0.05, 1.2, 0.3]), DT)
    before = ekf.estimate
    with pytest.raises(ValueError, match=match):
        getattr(ekf, method)(*args)
    after = ekf.estimate
    np.testing.assert_array_equal(after.state, before.state)
    np.testing.assert_array_equal(after.cov, before.cov)
    assert after.nis == before.nis


def test_bad_constructor_arguments_and_use_before_reset():
    for kwargs, match in [({"lam": 0.0}, "lam"), ({"lam": 1.5}, "lam"), ({"sigma": 0.0}, "sigma"),
                          ({"psi": (-1, 0, 0)}, "psi"), ({"psi": (1, 2)}, "psi")]:
        with pytest.raises(ValueError, match=match):
            GaitEKF(GAIT, **kwargs)
    with pytest.raises(RuntimeError, match="reset"):
        GaitEKF(GAIT).step(np.zeros(16), DT)
    assert GaitEKF.from_encoder_std(GAIT, 0.02).sigma == pytest.approx(4e-4)


def test_an_estimate_is_read_only_and_never_changes_afterwards():
    ekf = GaitEKF(GAIT)
    est = ekf.reset([0.0, 1.2, 0.3])
    est = ekf.step(GAIT.angles([0.05, 1.2, 0.3]), DT)
    kept = (est.alpha.copy(), est.alpha_dot.copy(), est.cov.copy())
    for _ in range(5):
        ekf.step(GAIT.angles([0.2, 1.25, 0.31]), DT)
    assert all(np.array_equal(a, b) for a, b in zip((est.alpha, est.alpha_dot, est.cov), kept))
    with pytest.raises(ValueError, match="read-only"):
        est.alpha[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        est.cov[0, 0] = 1.0


def test_leaving_joints_out_equals_the_textbook_update_on_the_joints_kept():
    """``use`` drops joints from the update exactly: the n x n update over the kept joints' rows alone; a
    left-out joint may read NaN, and its innovation is still reported where it reads a number."""
    rng = np.random.default_rng(12)
    keep = np.ones(GAIT.n_joints, dtype=bool)
    keep[[3, 8, 9]] = False
    for _ in range(10):
        x = np.array([rng.uniform(-3, 3), 1.1, rng.uniform(0.05, 0.6), *rng.normal(0, 0.5, 3)])
        L = rng.normal(0, 0.05, (6, 6))
        P = L @ L.T + np.diag(rng.uniform(1e-6, 1e-2, 6))
        theta = GAIT.angles(x[:3] + rng.normal(0, 0.02, 3)) + rng.normal(0, 0.01, GAIT.n_joints)
        theta[[3, 8]] = [2.5, 0.0]  # stuck and dead encoders: far from the gait
        theta[9] = np.nan  # and one that reports nothing
        ekf = GaitEKF(GAIT)
        x_new, P_new, nis, innovation = ekf._updated(x, P, theta, keep)
        # the reference: the textbook form with the kept rows only
        h, J = GAIT.angles_and_jacobian(x[:3])
        H = np.hstack([J[keep], np.zeros((keep.sum(), 3))])
        S = H @ P @ H.T + ekf.sigma * np.eye(keep.sum())
        K = P @ H.T @ np.linalg.inv(S)
        y = (theta - h)[keep]
        IKH = np.eye(6) - K @ H
        np.testing.assert_allclose(x_new, x + K @ y, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(P_new, IKH @ P @ IKH.T + ekf.sigma * K @ K.T, rtol=1e-7, atol=1e-13)
        assert nis == pytest.approx(y @ np.linalg.inv(S) @ y, rel=1e-8)
        np.testing.assert_allclose(innovation[:9], (theta - h)[:9])
        assert np.isnan(innovation[9])
    # every joint kept is the default update, to the bit
    ekf_a, ekf_b = GaitEKF(GAIT), GaitEKF(GAIT)
    theta = GAIT.angles([0.3, 1.0, 0.3]) + 0.01
    for ekf in (ekf_a, ekf_b):
        ekf.reset([0.2, 1.0, 0.3])
    a = ekf_a.step(theta, 0.05)
    b = ekf_b.step(theta, 0.05, use=np.ones(GAIT.n_joints, dtype=bool))
    assert np.array_equal(a.state, b.state) and np.array_equal(a.cov, b.cov)
    assert np.array_equal(ekf_a.innovation, ekf_b.innovation) and np.isfinite(ekf_a.innovation).all()


def test_use_is_checked_and_a_refused_update_leaves_the_state_unchanged():
    ekf = GaitEKF(GAIT)
    ekf.reset([0.2, 1.0, 0.3])
    theta = GAIT.angles([0.3, 1.0, 0.3])
    before = ekf.estimate
    bad_nan = theta.copy()
    bad_nan[2] = np.nan
    use = np.ones(GAIT.n_joints, dtype=bool)
    with pytest.raises(ValueError, match="used joints \\[2\\]"):
        ekf.step(bad_nan, 0.05, use=use)
    with pytest.raises(ValueError, match="every joint"):
        ekf.step(theta, 0.05, use=np.zeros(GAIT.n_joints, dtype=bool))
    with pytest.raises(ValueError, match="boolean mask"):
        ekf.step(theta, 0.05, use=np.ones(GAIT.n_joints))
    with pytest.raises(ValueError, match="boolean mask"):
        ekf.update(theta, use=use[:-1])
    assert np.array_equal(ekf.estimate.state, before.state) and np.isnan(ekf.innovation).all()
    use[2] = False
    est = ekf.step(bad_nan, 0.05, use=use)  # left out, the NaN is fine
    assert np.isfinite(est.state).all() and np.isnan(ekf.innovation[2]) and np.isfinite(ekf.innovation[3])
    ekf.predict(0.05)
    assert np.isnan(ekf.innovation).all()  # a prediction alone has no residual


# ------------------------------------------------------------------- what the mutation tester found unchecked
def test_update_with_a_mask_leaves_out_a_joint_that_reads_nothing():
    ekf = GaitEKF(GAIT)
    ekf.reset([0.3, 1.0, 0.3])
    theta = GAIT.angles(np.array([0.32, 1.0, 0.3]))
    theta[5] = np.nan
    use = np.ones(16, dtype=bool)
    use[5] = False
    est = ekf.update(theta, use=use)
    assert np.all(np.isfinite(est.state)) and np.isnan(ekf.innovation[5]) and np.isfinite(ekf.innovation[4])
    with pytest.raises(ValueError, match="non-finite"):
        ekf.update(theta)  # without the mask the NaN is refused


def test_an_ordinary_update_is_not_reported_as_a_twin_mapping():
    ekf = GaitEKF(GAIT)
    ekf.reset([0.3, 0.6, 0.3])  # A below 1 rad, well inside the canonical domain
    est = ekf.step(GAIT.angles(np.array([0.35, 0.6, 0.3])), 0.05)
    assert est.twin_mapped is False and est.alpha[1] < 1.0


@pytest.mark.parametrize("bad, match", [
    ("state", "the update produced a non-finite state"),
    ("indefinite", "not positive definite or not finite; the filter state is unchanged"),
    ("non-finite P", "not positive definite or not finite; the filter state is unchanged"),
])
def test_a_non_finite_or_indefinite_result_is_refused_and_the_state_kept(monkeypatch, bad, match):
    ekf = GaitEKF(GAIT)
    before = ekf.reset([0.3, 1.0, 0.3])
    x, P = np.array(before.state), np.array(before.cov)
    if bad == "state":
        x[0] = np.nan
    elif bad == "indefinite":
        P[0, 0] = -1.0  # finite, symmetric, not positive definite
    else:
        P[1, 1] = np.inf
    monkeypatch.setattr(ekf, "_updated", lambda *args: (x, P, 1.0, np.zeros(16)))
    with pytest.raises(ValueError, match=match):
        ekf.update(GAIT.angles(np.array([0.3, 1.0, 0.3])))
    assert np.array_equal(ekf.estimate.state, before.state) and np.array_equal(ekf.estimate.cov, before.cov)
