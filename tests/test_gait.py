"""The gait functions: shapes, the analytic Jacobian, the serpenoid it specialises, and its exact twins."""

import numpy as np
import pytest

from snake_gym.gait import (
    HALF_PI,
    PAPER_NU_RAD,
    PAPER_RHO_PHI_RAD,
    CompoundSerpenoid,
    HelixGait,
    canonical_alpha,
    cycles_to_rad,
    wrap_angle,
)

rng = np.random.default_rng(20130506)


def random_alphas(k):
    return np.column_stack([rng.uniform(-10, 10, k), rng.uniform(0.1, 1.5, k), rng.uniform(-1.5, 1.5, k)])


def test_angles_follow_eq3_and_batch_matches_single():
    gait = HelixGait(16)
    alphas = random_alphas(7)
    batch = gait.angles(alphas)
    assert batch.shape == (7, 16)
    for alpha, row in zip(alphas, batch):
        phi, amp, nu = alpha
        n = np.arange(16)
        expected = np.where(n % 2 == 0, amp * np.sin(phi + nu * n), amp * np.sin(phi + nu * n + np.pi / 2))
        np.testing.assert_allclose(gait.angles(alpha), expected, atol=1e-12)
        np.testing.assert_allclose(row, expected, atol=1e-12)
    assert gait.angles(alphas.reshape(7, 1, 3)).shape == (7, 1, 16)


def test_even_joints_are_lateral():
    gait = HelixGait(6)
    assert gait.lateral.tolist() == [True, False, True, False, True, False]


def test_jacobian_matches_central_differences():
    gait = HelixGait(16)
    alphas = random_alphas(20)
    jac = gait.jacobian(alphas)
    assert jac.shape == (20, 16, 3)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        numeric = (gait.angles(alphas + e) - gait.angles(alphas - e)) / (2 * h)
        np.testing.assert_allclose(jac[..., i], numeric, atol=1e-7)
    theta, _ = gait.angles_and_jacobian(alphas)  # (jacobian() is angles_and_jacobian()'s second half)
    np.testing.assert_array_equal(theta, gait.angles(alphas))


def test_helix_is_the_compound_serpenoid_specialised():
    gait = HelixGait(16)
    amp, nu, rate = 1.2, 0.3, 0.7
    serp = gait.as_serpenoid(amp, nu, phi_rate=rate)
    t = np.linspace(0, 5, 11)
    alphas = np.column_stack([rate * t, np.full_like(t, amp), np.full_like(t, nu)])
    np.testing.assert_allclose(serp.angles(t), gait.angles(alphas), atol=1e-12)
    # The general form really is more general: offsets and unequal waves change the shape.
    other = CompoundSerpenoid(16, amp_lat=1.2, amp_dor=0.8, nu_lat=0.3, nu_dor=0.5, beta_lat=0.1, delta=0.0)
    assert np.abs(other.angles(0.0) - serp.angles(0.0)).max() > 0.1


@pytest.mark.parametrize(
    "twin",
    [
        lambda p, a, n: (p + np.pi, -a, n),
        lambda p, a, n: (np.pi - p, a, np.pi - n),
        lambda p, a, n: (p, a, n + 2 * np.pi),
    ],
    ids=["amplitude-sign", "reflection", "nu-period"],
)
def test_documented_twins_give_identical_angles(twin):
    gait = HelixGait(16)
    for alpha in random_alphas(10):
        np.testing.assert_allclose(gait.angles(twin(*alpha)), gait.angles(alpha), atol=1e-12)


def test_not_every_transformation_is_a_twin():
    # Guard against a test that passes for any map: nu -> -nu is not a symmetry.
    gait = HelixGait(16)
    alpha = np.array([0.3, 1.2, 0.3])
    assert np.abs(gait.angles([0.3, 1.2, -0.3]) - gait.angles(alpha)).max() > 0.1


def test_canonical_alpha_lands_in_domain_with_same_shape_and_consistent_signs():
    gait = HelixGait(16)
    wild = np.column_stack([rng.uniform(-20, 20, 200), rng.uniform(-1.5, 1.5, 200), rng.uniform(-10, 10, 200)])
    for alpha in wild:
        canon, sign = canonical_alpha(alpha)
        assert canon[1] >= 0 and abs(canon[2]) <= HALF_PI
        np.testing.assert_allclose(gait.angles(canon), gait.angles(alpha), atol=1e-10)
        # sign is the derivative of the (piecewise affine) map: a small move maps to sign * move.
        d = 1e-7 * rng.standard_normal(3)
        moved, _ = canonical_alpha(alpha + d)
        if np.all(np.abs(moved - canon) < 1e-5):  # same branch
            np.testing.assert_allclose(moved - canon, sign * d, atol=1e-12)
    inside = np.array([1.0, 0.8, 0.4])
    canon, sign = canonical_alpha(inside)
    np.testing.assert_array_equal(canon, inside)
    np.testing.assert_array_equal(sign, np.ones(3))


def test_paper_numbers_in_radians():
    assert PAPER_NU_RAD == pytest.approx(0.0942, abs=1e-4)  # the value the docs quote
    assert PAPER_RHO_PHI_RAD == pytest.approx(0.314, abs=1e-3)
    assert cycles_to_rad(1.0) == pytest.approx(2 * np.pi)
    np.testing.assert_allclose(wrap_angle([np.pi, -np.pi, 3 * np.pi + 0.1]), [-np.pi, -np.pi, -np.pi + 0.1])


@pytest.mark.parametrize("bad", [[1.0, 2.0], np.zeros((2, 4))])
def test_bad_alpha_shape_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="alpha must have shape"):
        HelixGait(16).angles(bad)


@pytest.mark.parametrize("n", [3, 0, 4.5])
def test_bad_joint_count(n):
    with pytest.raises(ValueError, match="n_joints"):
        HelixGait(n)


# ------------------------------------------------------------------- edges the mutation tester found untested
def test_cycles_convert_to_radians():
    assert cycles_to_rad(0.5) == pytest.approx(np.pi)
    np.testing.assert_allclose(cycles_to_rad([1, 0.25]), [2 * np.pi, np.pi / 2])


def test_the_default_gait_is_the_papers_16_joints_and_four_is_the_fewest():
    assert HelixGait().n_joints == 16 and HelixGait().angles(np.array([0.0, 1.0, 0.3])).shape == (16,)
    assert HelixGait(4).n_joints == 4
    with pytest.raises(ValueError):
        HelixGait(3)


def test_phase_is_the_argument_of_each_joints_sine():
    gait = HelixGait(6)
    alpha = np.array([0.4, 1.1, 0.3])
    phase = gait.phase(alpha)
    np.testing.assert_allclose(gait.angles(alpha), alpha[1] * np.sin(phase), atol=1e-15)
    np.testing.assert_allclose(np.diff(phase[::2]), 2 * alpha[2])  # lateral joints: nu apart per joint
    np.testing.assert_allclose(phase[1] - phase[0], alpha[2] + np.pi / 2)  # a dorsal joint: + pi/2


def test_the_serpenoid_rolls_at_one_radian_per_second_by_default():
    gait = HelixGait(8)
    serpenoid = gait.as_serpenoid(0.9, 0.3)
    np.testing.assert_allclose(serpenoid.angles(2.0), gait.angles(np.array([2.0, 0.9, 0.3])), atol=1e-12)


@pytest.mark.parametrize("alpha", [[0.3, 0.0, 0.2], [0.3, 1.0, HALF_PI], [0.3, 1.0, -HALF_PI]])
def test_a_shape_already_canonical_on_the_boundary_is_left_alone(alpha):
    """A = 0 and |nu| = pi/2 lie inside the canonical domain (A >= 0, |nu| <= pi/2): no twin, no sign flip."""
    alpha_c, sign = canonical_alpha(alpha)
    assert np.array_equal(alpha_c, alpha) and np.array_equal(sign, np.ones(3))
