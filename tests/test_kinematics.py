"""Forward kinematics of the chain, the helix fit, and the helix-for-pole map checked against them."""

from pathlib import Path

import numpy as np
import pytest
import scipy
from scipy import optimize

from snake_gym import kinematics
from snake_gym.gait import HelixGait
from snake_gym.kinematics import fit_helix, forward_kinematics, helix_for_pole

# CMU SEA snake proportions (method.md section 1): 6.5 cm joint to joint, 5.08 cm diameter.
L_SEA, R_SEA = 0.065, 0.0254


def test_straight_chain_and_joint_axes():
    pts, rots = forward_kinematics(np.zeros(4), 0.1)
    assert pts.shape == (6, 3) and rots.shape == (5, 3, 3)
    np.testing.assert_allclose(pts[:, 0], np.arange(6) * 0.1)
    np.testing.assert_allclose(pts[:, 1:], 0.0, atol=1e-15)
    # Joint 0 is lateral: it turns the rest of the chain about z, in the xy plane.
    pts, _ = forward_kinematics([np.pi / 2, 0, 0, 0], 0.1)
    np.testing.assert_allclose(pts[2], [0.1, 0.1, 0.0], atol=1e-12)
    # Joint 1 is dorsal: about y, out of the xy plane (a right-handed turn about y sends x to -z).
    pts, _ = forward_kinematics([0, np.pi / 2, 0, 0], 0.1)
    np.testing.assert_allclose(pts[3], [0.2, 0.0, -0.1], atol=1e-12)


def _least_squares(residual, p0):
    """The refinement as the fit first called it: ``least_squares(method="lm")``, its ``(x, residual at x)``."""
    sol = optimize.least_squares(residual, p0, method="lm")
    return sol.x, sol.fun


def _pinned_scipy() -> str | None:
    """The scipy of the pinned stack (constraints.txt), under which the fit is least_squares's to the last bit;
    None without the file."""
    path = Path(__file__).resolve().parents[1] / "constraints.txt"
    lines = path.read_text().splitlines() if path.is_file() else []
    return next((line.split("==")[1].strip() for line in lines if line.startswith("scipy==")), None)


FIELDS = ("axis_point", "axis_dir", "radius_m", "pitch_m", "rms_m", "turns")


def test_the_helix_fit_is_least_squares_levenberg_marquardt_to_the_last_bit(monkeypatch):
    """The fit calls MINPACK's lmder with a forward-difference Jacobian of its own (kinematics
    ``_levenberg_marquardt``): under the pinned scipy, every field of the fit is what ``least_squares(method="lm")``
    gives, to the last bit, so that no placement, and no recorded episode, moved when it replaced that call;
    under another scipy, the same to the fit's tolerance.  Chains of every shape the maps search, at random
    phases and module lengths."""
    rng = np.random.default_rng(11)
    gait = HelixGait(16)
    exact = scipy.__version__ == _pinned_scipy()
    for _ in range(60):
        nu = rng.uniform(0.03, 0.6)
        alpha = (rng.uniform(0, 2 * np.pi), min(rng.uniform(2.1, 6.0) * nu, np.pi / 2), nu)
        pts, _ = forward_kinematics(gait.angles(alpha), rng.uniform(0.03, 0.08))
        fit = fit_helix(pts)
        with monkeypatch.context() as m:
            m.setattr(kinematics, "_levenberg_marquardt", _least_squares)
            expected = fit_helix(pts)
        for field in FIELDS:
            got, want = getattr(fit, field), getattr(expected, field)
            if exact:
                assert np.array_equal(got, want), field
            else:
                np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9, err_msg=field)
    # the Jacobian is the 2-point forward difference least_squares forms (scipy's own, under the pinned scipy)
    residual = lambda p: np.sin(p[:, None] * np.arange(1, 8)).sum(axis=0) * p[0] ** 2  # noqa: E731
    for p in (rng.normal(size=5), np.array([0.0, -0.0, 3.0, -2e-9, 1e5])):
        jac = kinematics._forward_difference_jacobian(residual, p)
        assert np.array_equal(jac, kinematics._forward_difference_jacobian(residual, p, residual(p)))
        if exact:
            from scipy.optimize._numdiff import approx_derivative
            assert np.array_equal(jac, approx_derivative(residual, p, method="2-point"))


def test_fit_recovers_a_sampled_helix():
    radius, pitch = 0.08, -0.25  # a left-handed helix
    s = np.linspace(0, 3.5 * 2 * np.pi, 30)
    local = np.column_stack([radius * np.cos(s), radius * np.sin(s), pitch * s / (2 * np.pi)])
    axis = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    # An arbitrary rotation taking z to `axis`, plus an offset.
    e1 = np.cross(axis, [1.0, 0, 0])
    e1 /= np.linalg.norm(e1)
    rot = np.column_stack([e1, np.cross(axis, e1), axis])
    pts = local @ rot.T + np.array([0.3, -0.1, 0.2])
    fit = fit_helix(pts)
    assert fit.radius_m == pytest.approx(radius, rel=1e-6)
    assert fit.pitch_m == pytest.approx(pitch, rel=1e-6)
    assert abs(fit.axis_dir @ axis) == pytest.approx(1.0, abs=1e-9)
    assert fit.rms_m < 1e-9
    np.testing.assert_allclose(fit.distance_to_axis(pts), radius, rtol=1e-6)


# R/L and pitch/L of the chain's helix from an independent forward-kinematics prototype (method.md section 1).
TABLE = [(0.094, 1.2, 1.59, 1.48), (0.2, 1.2, 1.45, 3.02), (0.3, 1.2, 1.29, 4.00), (0.4, 1.2, 1.10, 4.70),
         (0.6, 1.2, 0.79, 4.94), (0.094, 1.45, 1.31, 1.01), (0.2, 1.45, 1.22, 2.24), (0.3, 1.45, 1.12, 2.95),
         (0.4, 1.45, 0.99, 3.52), (0.6, 1.45, 0.75, 3.94)]


@pytest.mark.parametrize("nu, amp, r_over_l, pitch_over_l", TABLE)
def test_chain_geometry_matches_independent_prototype(nu, amp, r_over_l, pitch_over_l):
    pts, _ = forward_kinematics(HelixGait(16).angles([0.0, amp, nu]), 1.0)
    fit = fit_helix(pts)
    assert fit.radius_m == pytest.approx(r_over_l, rel=0.03)
    assert abs(fit.pitch_m) == pytest.approx(pitch_over_l, rel=0.10)


@pytest.mark.parametrize("pole_diameter_m, kwargs", [
    (0.05, {}), (0.075, {}), (0.10, {}), (0.15, {}),  # the default rule, A = 3 nu
    (0.075, {"nu": 0.34}), (0.10, {"nu": 0.34}), (0.15, {"nu": 0.2}),  # amplitude solved at fixed nu
    (0.05, {"amplitude": 1.2}), (0.10, {"amplitude": 1.0}),  # nu solved at fixed amplitude
])
def test_helix_for_pole_wraps_without_penetrating(pole_diameter_m, kwargs):
    wrap = helix_for_pole(pole_diameter_m, L_SEA, R_SEA, **kwargs)
    if "nu" in kwargs:
        assert wrap.nu == kwargs["nu"]
    elif "amplitude" in kwargs:
        assert wrap.amplitude == kwargs["amplitude"]
    else:
        assert wrap.amplitude == pytest.approx(3 * wrap.nu)
    target = pole_diameter_m / 2 + R_SEA
    assert 0 < wrap.amplitude <= np.pi / 2 and 0 < wrap.nu < np.pi / 2
    # Independent of the map's own closed-form segment distance: sample every module's centreline.
    pts, _ = forward_kinematics(HelixGait(16).angles(wrap.alpha), L_SEA)
    s = np.linspace(0, 1, 101)[:, None, None]
    samples = (pts[:-1] + s * (pts[1:] - pts[:-1])).reshape(-1, 3)
    dist = wrap.fit.distance_to_axis(samples)
    assert dist.min() == pytest.approx(target, abs=2e-4)  # touches the pole, nowhere inside it
    # Wrapped, not merely touching at one point: every module's closest point is within 1.5 cm of the pole.
    closest = wrap.fit.segment_distance_to_axis(pts)
    assert closest.max() - target < 0.015
    assert abs(wrap.pitch_m) >= 2 * R_SEA


def squeezed_contact_radius(wrap, squeeze=0.1):
    """Largest, over six phases, of the contact radius of the wrap's shape with its amplitude raised."""
    gait, radii = HelixGait(16), []
    for phi in np.linspace(0, np.pi, 6, endpoint=False):
        pts, _ = forward_kinematics(gait.angles([phi, wrap.amplitude + squeeze, wrap.nu]), L_SEA)
        radii.append(fit_helix(pts).segment_distance_to_axis(pts).min())
    return max(radii)


@pytest.mark.parametrize("pole_diameter_m", [0.05, 0.075, 0.10, 0.15])
def test_default_wrap_tightens_when_squeezed(pole_diameter_m):
    # Curvature compliance grips by commanding A + rho_A: at the default wrap that must shrink the coil at every
    # phase, or the squeeze lets go.
    wrap = helix_for_pole(pole_diameter_m, L_SEA, R_SEA)
    assert squeezed_contact_radius(wrap) < pole_diameter_m / 2 + R_SEA - 0.003


def test_wrap_below_a_equals_2nu_loosens_when_squeezed():
    # The trap the default rule avoids: a 5 cm pole wrapped at A = 1.0 rad needs nu = 0.53 > A / 2, and there a
    # tighter amplitude opens the coil (the robot fell off when placed so).
    wrap = helix_for_pole(0.05, L_SEA, R_SEA, amplitude=1.0)
    assert wrap.amplitude < 2 * wrap.nu
    assert squeezed_contact_radius(wrap) > 0.05 / 2 + R_SEA


def test_helix_for_pole_solves_amplitude_at_fixed_nu_monotonically():
    amps = [helix_for_pole(d, L_SEA, R_SEA, nu=0.34).amplitude for d in (0.06, 0.08, 0.10)]
    assert amps[0] > amps[1] > amps[2]  # narrower pole -> tighter curl


def test_helix_for_pole_refuses_unreachable_and_bad_input():
    with pytest.raises(ValueError, match="reachable range"):
        helix_for_pole(0.5, L_SEA, R_SEA, nu=0.34)
    with pytest.raises(ValueError, match="reachable range is 5.2"):  # 5 cm needs more torsion than 0.34
        helix_for_pole(0.05, L_SEA, R_SEA, nu=0.34)
    with pytest.raises(ValueError, match="pole_diameter_m"):
        helix_for_pole(-0.1, L_SEA, R_SEA)
    with pytest.raises(ValueError, match="nu must"):
        helix_for_pole(0.1, L_SEA, R_SEA, nu=2.0)
