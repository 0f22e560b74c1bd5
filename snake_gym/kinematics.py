"""Forward kinematics of the snake's chain, helix fitting, and the helix-for-pole map.

The chain model (the MuJoCo robot is built to match it exactly):

* ``n_joints + 1`` identical rigid modules of joint-to-joint length ``L`` (m), joined by ``n_joints`` single-axis
  joints.  Module 0 is the head; its base frame is the chain frame, with the body's x axis along the module.
* Backbone points ``P_0 .. P_{n_joints+1}``: ``P_0`` the head's free end, ``P_{j+1}`` joint ``j``, the last
  point the tail's free end.  Each module is the segment between consecutive points.
* Joint ``j`` turns the next module about the current module's body z axis if it is lateral (even ``j``)
  and about its body y axis if dorsal (odd ``j``), by ``theta_j`` (rad, right-handed).

:func:`helix_for_pole` answers the question a simulator and an open-loop gait both ask: which helix gait
parameters wrap a pole of a given diameter.  It works on the exact discrete chain, not on the continuous
curvature/torsion approximation, because 16 joints bent by more than a radian each are far from continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from snake_gym.gait import HALF_PI, TWO_PI, HelixGait, lateral_mask


class PlacementError(ValueError):
    """The robot cannot be placed where it was asked to be: a ``ValueError`` whose fields say why and where, so
    that callers reword it for their own arguments without matching its text.

    Attributes:
        reason: ``"cannot wrap"`` (no helix of these modules wraps the diameter at this ``nu`` and phase),
            ``"across change"`` (the placed robot would span a change of diameter) or ``"above top"`` (it would
            reach above the pole's or pipe's top).
        diameter_m: the diameter it was to be wrapped round, or inside (m).
        nu: the spatial frequency asked for (rad/joint), or None where it was to be solved.
        phase_rad: the placement's temporal position (rad), or None where it was not yet known.
        inside: True inside a pipe.
    """

    REASONS = ("cannot wrap", "across change", "above top")

    def __init__(self, message: str, *, reason: str, diameter_m: float, nu: float | None = None,
                 phase_rad: float | None = None, inside: bool = False):
        if reason not in self.REASONS:
            raise ValueError(f"reason must be one of {self.REASONS}, got {reason!r}")
        super().__init__(message)
        self.reason, self.diameter_m, self.nu, self.phase_rad, self.inside = reason, diameter_m, nu, phase_rad, inside

    def reworded(self, message: str) -> PlacementError:
        """The same failure (its fields kept) with another message."""
        return PlacementError(message, reason=self.reason, diameter_m=self.diameter_m, nu=self.nu,
                              phase_rad=self.phase_rad, inside=self.inside)

    def __reduce__(self):  # pickles with its fields (a worker process raises it to its parent)
        return (_placement_error, (str(self), self.reason, self.diameter_m, self.nu, self.phase_rad, self.inside))


def _placement_error(message, reason, diameter_m, nu, phase_rad, inside) -> PlacementError:
    return PlacementError(message, reason=reason, diameter_m=diameter_m, nu=nu, phase_rad=phase_rad, inside=inside)


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def forward_kinematics(theta, module_length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Backbone points and module orientations of the chain for joint angles ``theta``.

    Args:
        theta: joint angles (rad), shape ``(n_joints,)``.
        module_length_m: joint-to-joint length ``L`` (m).

    Returns:
        ``(points, rotations)``: ``points`` of shape ``(n_joints + 2, 3)`` (m) in the head's base frame, and the
        world-from-module rotation of every module, shape ``(n_joints + 1, 3, 3)``.
    """
    theta = np.asarray(theta, dtype=float).reshape(-1)
    lateral = lateral_mask(theta.size)
    rotations = np.empty((theta.size + 1, 3, 3))
    rotations[0] = np.eye(3)
    for j, (angle, is_lateral) in enumerate(zip(theta, lateral)):
        rotations[j + 1] = rotations[j] @ (_rot_z(angle) if is_lateral else _rot_y(angle))
    steps = module_length_m * rotations[:, :, 0]  # each module's body x axis, scaled
    points = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    return points, rotations


@dataclass(frozen=True)
class HelixFit:
    """A helix (a cylinder plus a pitch) fitted to a set of backbone points.

    Attributes:
        axis_point: a point on the axis (m), shape ``(3,)``.
        axis_dir: unit axis direction, shape ``(3,)``, oriented so the points advance along it from head to tail.
        radius_m: cylinder radius through the points (m).
        pitch_m: axial advance per turn (m), positive for a right-handed helix about ``axis_dir``.
        rms_m: root-mean-square distance of the points from the cylinder (m): how helical the chain is.
        turns: how many times the points go round the axis, first to last.
    """

    axis_point: np.ndarray
    axis_dir: np.ndarray
    radius_m: float
    pitch_m: float
    rms_m: float
    turns: float

    def distance_to_axis(self, points) -> np.ndarray:
        """Distance (m) of points ``(..., 3)`` from the axis."""
        rel = np.asarray(points, dtype=float) - self.axis_point
        return np.linalg.norm(_perpendicular_part(rel, self.axis_dir), axis=-1)

    def segment_distance_to_axis(self, points) -> np.ndarray:
        """Closest distance (m) from the axis to each segment between consecutive ``points``; shape ``(K-1,)``.

        For a module of radius ``r`` wrapped around a pole of radius ``r_p`` this must be at least
        ``r_p + r``, and equals it where the module touches.
        """
        rel = np.asarray(points, dtype=float) - self.axis_point
        perp = _perpendicular_part(rel, self.axis_dir)
        a, d = perp[:-1], perp[1:] - perp[:-1]
        dd = np.einsum("ij,ij->i", d, d)
        s = np.clip(-np.einsum("ij,ij->i", a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        return np.linalg.norm(a + s[:, None] * d, axis=1)


def _perpendicular_part(rel: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The part of vectors ``rel`` ``(..., 3)`` perpendicular to unit vector ``u``."""
    return rel - (rel @ u)[..., None] * u


def _perpendicular_basis(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


#: The tolerances of the helix fit's Levenberg-Marquardt iteration: ``scipy.optimize.least_squares``'s defaults.
_LM_TOLERANCE = 1e-8
#: The relative step of its forward-difference Jacobian: the square root of the float64 machine epsilon.
_FD_STEP = float(np.finfo(np.float64).eps) ** 0.5


def _forward_difference_jacobian(residual, p: np.ndarray, f0: np.ndarray | None = None) -> np.ndarray:
    """The Jacobian of ``residual`` at ``p`` by forward differences, formed as ``least_squares``'s default
    (``jac="2-point"``) forms it (scipy's documentation of ``rel_step``): parameter ``i`` stepped by
    ``h_i = sqrt(eps) sign(p_i) max(1, |p_i|)`` (``+`` at 0), the difference divided by the step as represented,
    ``(p_i + h_i) - p_i``.  ``f0``: the residual at ``p`` where the caller has it."""
    if f0 is None:
        f0 = residual(p)
    h = _FD_STEP * ((p >= 0).astype(float) * 2 - 1) * np.maximum(1.0, np.abs(p))
    jac = np.empty((f0.size, p.size))
    for i in range(p.size):
        stepped = p.copy()
        stepped[i] = p[i] + h[i]
        jac[:, i] = (residual(stepped) - f0) / ((p[i] + h[i]) - p[i])
    return jac


def _levenberg_marquardt(residual, p0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(p, residual at p)``: MINPACK's ``lmder`` from ``p0``, with the Jacobian of
    :func:`_forward_difference_jacobian`, the tolerances and step bound of ``least_squares(method="lm")``
    (``ftol = xtol = gtol = 1e-8``, ``factor`` 100, at most ``100 n`` evaluations, the scaling from the
    Jacobian), called through ``scipy.optimize.leastsq``.  Under scipy 1.16-1.17 (whose ``least_squares``
    makes that very call) it is ``least_squares(residual, p0, method="lm")`` to the last bit
    (``tests/test_kinematics.py``), at about 40 % less cost (1.8 ms a fit against 2.9): the helix fit runs
    some 15 times per start phase when an environment places its robot, and scipy's general machinery around
    each evaluation was most of an environment's construction.  Its numbers no longer depend on
    ``least_squares``'s defaults (scipy 1.15's differ).  As before, a fit that stops at the evaluation bound is
    kept: the map's checks (turns, radius, pitch) judge the helix, not the optimiser's status."""
    last = {}

    def fun(q):
        last["p"], last["f"] = q.tobytes(), residual(q)
        return last["f"]

    def jac(q):  # lmder asks for the Jacobian where it has just evaluated the residual: that value is reused
        return _forward_difference_jacobian(residual, q, last["f"] if last.get("p") == q.tobytes() else None)

    p, _, info, _, _ = optimize.leastsq(fun, p0, Dfun=jac, full_output=True, ftol=_LM_TOLERANCE,
                                        xtol=_LM_TOLERANCE, gtol=_LM_TOLERANCE, maxfev=100 * p0.size,
                                        factor=100.0)
    return p, info["fvec"]


def fit_helix(points) -> HelixFit:
    """Least-squares helix (cylinder and pitch) through backbone points ``(K, 3)``, ``K >= 6``.

    The axis direction starts as the direction in which the chords between consecutive points vary least (for a
    helix the chords all advance the same amount along the axis), the cross-section as an algebraic circle fit;
    a nonlinear least-squares fit of the cylinder then refines both.  The pitch comes from a straight-line fit of
    the axial coordinate against the unwrapped angle about the axis.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 6:
        raise ValueError(f"points must have shape (K, 3) with K >= 6, got {pts.shape}")
    chords = np.diff(pts, axis=0)
    _, eigvec = np.linalg.eigh(np.cov(chords.T))
    u0 = eigvec[:, 0]
    if chords.sum(axis=0) @ u0 < 0:
        u0 = -u0
    e1, e2 = _perpendicular_basis(u0)

    def circle_init(b1, b2):
        xy = np.column_stack([pts @ b1, pts @ b2])
        # Kasa fit: x^2 + y^2 = 2 a x + 2 b y + c, linear in (a, b, c).
        lhs = np.column_stack([2 * xy, np.ones(len(xy))])
        (a, b, c), *_ = np.linalg.lstsq(lhs, (xy**2).sum(axis=1), rcond=None)
        return np.array([a, b]), float(np.sqrt(max(c + a * a + b * b, 0.0)))

    centre0, radius0 = circle_init(e1, e2)

    # The fit evaluates these some 40 times each: the norms are written out as np.linalg.norm computes them for
    # real vectors (the square root of the sum of squares, dot for one vector), without its checks.
    def unpack(p):
        # Axis direction tilted from u0 by small angles (p0, p1) towards e1, e2; centre in the (e1, e2) plane.
        u = u0 + p[0] * e1 + p[1] * e2
        u /= np.sqrt(u.dot(u))
        return u, p[2] * e1 + p[3] * e2

    def residual(p):
        u, c = unpack(p)
        perp = _perpendicular_part(pts - c, u)
        return np.sqrt(np.add.reduce(perp * perp, axis=1)) - p[4]

    x, fvec = _levenberg_marquardt(residual, np.array([0.0, 0.0, *centre0, radius0]))
    u, centre = unpack(x)
    radius = float(abs(x[4]))

    if (pts[-1] - pts[0]) @ u < 0:
        u = -u  # axis_dir points from head to tail
    b1, b2 = _perpendicular_basis(u)
    rel = pts - centre
    azimuth = np.unwrap(np.arctan2(rel @ b2, rel @ b1))
    slope = np.polyfit(azimuth, rel @ u, 1)[0]  # metres per radian about u; > 0 for a right-handed helix
    return HelixFit(
        axis_point=centre,
        axis_dir=u,
        radius_m=radius,
        pitch_m=float(TWO_PI * slope),
        rms_m=float(np.sqrt(np.mean(fvec**2))),
        turns=float(abs(azimuth[-1] - azimuth[0]) / TWO_PI),
    )


@dataclass(frozen=True)
class PoleWrap:
    """Helix gait parameters that wrap a pole, with the geometry they produce.

    Attributes:
        amplitude: gait amplitude ``A`` (rad).
        nu: spatial frequency ``nu`` (rad/joint).
        phi: the temporal position the geometry was evaluated at (rad).
        contact_radius_m: smallest distance from the pole axis to a module's centreline (m); equals
            ``pole radius + module radius`` when the modules touch the pole.  Inside a pipe (``inside``), the
            largest, equal to ``bore radius - module radius`` where the outermost modules touch the wall.
        pitch_m: signed helix pitch (m) of the wrapped chain.
        fit: the :class:`HelixFit` of the chain's backbone (its axis is the pole axis, in the head's frame).
        inside: True for a helix pressing outward inside a pipe (:func:`helix_for_pipe`).
    """

    amplitude: float
    nu: float
    phi: float
    contact_radius_m: float
    pitch_m: float
    fit: HelixFit
    inside: bool = False

    @property
    def alpha(self) -> np.ndarray:
        """``(phi, A, nu)`` for :class:`~snake_gym.gait.HelixGait`."""
        return np.array([self.phi, self.amplitude, self.nu])


#: Fewest turns round the pole the map accepts: less than a full turn does not enclose the pole.
MIN_WRAP_TURNS = 1.0
#: How far outside the reachable range of contact radii a target may lie and still be placed at the range's end
#: (m): 0.1 mm.  The range's ends move with the placement phase, and a 5 cm pole at the widening's nu sits at
#: the end of it (at 9 pi/15 the explore run of the property tests found it 0.03 mm out: a least contact radius
#: of 5.0431 cm for a 5.04 cm target).
RADIUS_TOLERANCE_M = 1e-4
#: Largest amplitude the map will return (rad): the joints' +-pi/2 range.
MAX_WRAP_AMPLITUDE = HALF_PI
#: Default shape rule of the map when neither ``nu`` nor ``amplitude`` is given: ``A = 3 nu``.  A tighter
#: amplitude only tightens the coil while ``A`` is well above ``2 nu`` (continuous helix:
#: ``R = L (A/2) / ((A/2)^2 + nu^2)`` peaks at ``A = 2 nu``); below, squeezing *loosens* the coil and the robot
#: falls off (seen on a 5 cm pole wrapped at A = 1.0, nu = 0.53).  At ``A = 3 nu`` a 0.1 rad squeeze shrinks the
#: contact radius by more than 3 mm on 5-15 cm poles at every phase (tests/test_kinematics.py).
DEFAULT_AMPLITUDE_PER_NU = 3.0
#: The pipe map's shape rule when neither ``nu`` nor ``amplitude`` is given: ``A = 5 nu``.  Inside a pipe the
#: chain presses the wall by *opening*, towards the radius's peak at ``A = 2 nu``, where an amplitude offset
#: widens the coil less and less: at ``A = 3 nu`` the robot slid over 2 cm in the settle at 4-6 of 6 start phases
#: in 22, 26 and 30 cm pipes (0.2 rad press), at ``A = 4 nu`` at most 14 mm, at ``A = 5 nu`` at most 4 mm
#: (``probes/physics_settings.py --pipe-settles``)
#: (``tests/test_pipe.py`` checks the settle at ``A = 5 nu``).
PIPE_AMPLITUDE_PER_NU = 5.0
#: The inner diameters (m) the default robot spans along ``A = 5 nu`` at every one of the environments' 12 start
#: phases ``k pi / 12``: below 22 cm the joints' +-pi/2 range runs out, above 38 cm the chain would go less than
#: once round (measured every 5 mm; ``tests/test_pipe.py`` checks the ends and the middle).
PIPE_DIAMETER_RANGE_M = (0.22, 0.38)
#: The inner diameters (m) in which the default robot, placed there, also *grips* at every start phase: the
#: settle (0.2 rad press) slides it less than 2 cm.  Measured every 2 cm at the 12 phases with the 24-stave wall
#: (``probes/physics_settings.py --pipe-settles``): at most 4.2 mm in 24-30 cm and 10.1 at 32; at 22 cm one
#: phase of 12 slid 37 mm (the joints near their range), at 34 cm one slid 25 mm, at 36 and 38 cm three slid up
#: to 61 and 152 mm (barely one turn).  The pipe tasks and the ``test_pipe`` split stay inside it.
PIPE_GRIP_RANGE_M = (0.24, 0.32)


def _wrap_geometry(gait: HelixGait, alpha, module_length_m: float, inside: bool = False) -> tuple[float, HelixFit]:
    """``(contact radius, fit)``: the least distance from the fitted axis to a module's centreline, or with
    ``inside`` the largest (a capsule's farthest point from an axis is at one of its segment's ends, so the
    largest distance of a backbone point)."""
    points, _ = forward_kinematics(gait.angles(alpha), module_length_m)
    fit = fit_helix(points)
    if inside:
        return float(fit.distance_to_axis(points).max()), fit
    return float(fit.segment_distance_to_axis(points).min()), fit


def helix_for_pole(
    pole_diameter_m: float,
    module_length_m: float,
    module_radius_m: float,
    *,
    n_joints: int = 16,
    nu: float | None = None,
    amplitude: float | None = None,
    amplitude_per_nu: float = DEFAULT_AMPLITUDE_PER_NU,
    phi: float = 0.0,
) -> PoleWrap:
    """Helix gait parameters whose chain wraps a pole of diameter ``pole_diameter_m`` with every module touching.

    The target is a contact radius (pole axis to module centreline) of ``pole_diameter_m / 2 + module_radius_m``.
    Three ways to pick the one free parameter: give ``nu`` (rad/joint) to solve for the amplitude, as a
    curvature-compliant controller with fixed torsion would; or give ``amplitude`` (rad) to solve for ``nu``;
    or give neither to solve both along ``A = amplitude_per_nu * nu`` (default 3, see
    :data:`DEFAULT_AMPLITUDE_PER_NU`: the shape then squeezes when its amplitude rises).  The geometry is that
    of the exact discrete chain (:func:`forward_kinematics`), evaluated at temporal position ``phi``.

    Search ranges: at fixed ``nu``, ``A`` on the branch where the radius falls as ``A`` rises, from
    ``max(2 nu, 0.2)`` (at most ``0.9 pi/2``) up to ``pi/2`` (below ``A = 2 nu`` the radius rises again: the
    same pole could be wrapped twice, the looser way with no squeeze authority); at fixed ``A``, ``nu`` in
    ``[0.02, 1.2]``; along the ray, ``nu`` from 0.02 to where ``A`` reaches ``pi/2``.

    Raises:
        ValueError: a non-positive size, or a pole that no parameters in those ranges reach with these modules
            (the message gives the reachable range), or a chain that would not go once round the pole, or a
            helix whose coils would overlap (pitch under one module diameter).
    """
    return _helix_for(pole_diameter_m, module_length_m, module_radius_m, n_joints=n_joints, nu=nu,
                      amplitude=amplitude, amplitude_per_nu=amplitude_per_nu, phi=phi, inside=False)


def helix_for_pipe(
    inner_diameter_m: float,
    module_length_m: float,
    module_radius_m: float,
    *,
    n_joints: int = 16,
    nu: float | None = None,
    amplitude: float | None = None,
    amplitude_per_nu: float = PIPE_AMPLITUDE_PER_NU,
    phi: float = 0.0,
) -> PoleWrap:
    """Helix gait parameters whose chain presses outward against the inside of a pipe of ``inner_diameter_m``.

    The pole's map turned inside out: the contact is on the outside of the helix, so the target is the largest
    distance from the axis to a module's centreline, ``inner_diameter_m / 2 - module_radius_m`` (the chain's
    outermost modules touch the wall; the discrete chain is not an even coil, and the settle's outward press
    brings the others out).  The same shapes, search ranges and checks as :func:`helix_for_pole`, but the
    default ray is ``A = 5 nu`` (:data:`PIPE_AMPLITUDE_PER_NU`): on the branch searched the coil *widens* as the
    amplitude falls, so inside a pipe a negative amplitude offset presses the wall (the command law applies the
    sign, :mod:`snake_gym.control_loop`), and far from the radius's peak at ``A = 2 nu`` it presses harder.
    The bores the default robot spans: :data:`PIPE_DIAMETER_RANGE_M`.

    Raises:
        ValueError: as :func:`helix_for_pole`, for a bore too wide (the chain would not go once round it) or
            too narrow (beyond the joints' range) for these modules.
    """
    return _helix_for(inner_diameter_m, module_length_m, module_radius_m, n_joints=n_joints, nu=nu,
                      amplitude=amplitude, amplitude_per_nu=amplitude_per_nu, phi=phi, inside=True)


def _helix_for(diameter_m, module_length_m, module_radius_m, *, n_joints, nu, amplitude, amplitude_per_nu, phi,
               inside) -> PoleWrap:
    noun, arg = ("pipe", "inner_diameter_m") if inside else ("pole", "pole_diameter_m")
    for name, value in ((arg, diameter_m), ("module_length_m", module_length_m),
                        ("module_radius_m", module_radius_m)):
        if not np.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be positive and finite, got {value!r}")
    gait = HelixGait(n_joints)
    target = 0.5 * diameter_m + (-module_radius_m if inside else module_radius_m)
    where = {"reason": "cannot wrap", "diameter_m": float(diameter_m), "nu": nu, "phase_rad": float(phi),
             "inside": inside}
    if target <= 0:
        raise PlacementError(f"{arg} = {diameter_m!r} m is no wider than a module ({2 * module_radius_m} m)", **where)

    # Each mode is a one-parameter family of shapes x -> (A, nu), searched over [lo, hi] for the target radius.
    if nu is not None:
        if not 0.0 < nu < HALF_PI:
            raise ValueError(f"nu must lie in (0, pi/2) rad/joint, got {nu!r}")
        # At fixed torsion the radius peaks near A = 2 nu (continuous helix: R = L (A/2) / ((A/2)^2 + nu^2))
        # and falls as the amplitude (curvature) rises beyond it: search that falling branch.
        lo, hi = min(max(2.0 * nu, 0.2), 0.9 * MAX_WRAP_AMPLITUDE), MAX_WRAP_AMPLITUDE
        shape = lambda x: (x, nu)  # noqa: E731
        what, fixed = "amplitude", f"nu = {nu:.3f} rad/joint"
    elif amplitude is not None:
        if not 0.0 < amplitude <= MAX_WRAP_AMPLITUDE:
            raise ValueError(f"amplitude must lie in (0, pi/2] rad, got {amplitude!r}")
        lo, hi = 0.02, 1.2  # contact radius falls as the torsion rises (at fixed amplitude)
        shape = lambda x: (amplitude, x)  # noqa: E731
        what, fixed = "nu", f"A = {amplitude:.3f} rad"
    else:
        k = float(amplitude_per_nu)
        if not (np.isfinite(k) and k > 2.0):
            raise ValueError(f"amplitude_per_nu must exceed 2 (the coil tightens with A only above A = 2 nu), "
                             f"got {amplitude_per_nu!r}")
        lo, hi = 0.02, MAX_WRAP_AMPLITUDE / k  # both curvature and torsion rise along the ray: radius falls
        shape = lambda x: (k * x, x)  # noqa: E731
        what, fixed = "nu and A", f"A = {k:g} nu"

    def f(x):
        return _wrap_geometry(gait, (phi, *shape(x)), module_length_m, inside)[0] - target

    f_lo, f_hi = f(lo), f(hi)
    if f_lo * f_hi <= 0:
        x = optimize.brentq(f, lo, hi, xtol=1e-10)
    else:
        # The target is outside the range.  Just outside (the range's ends move a little with the phase), the
        # end nearest it: a contact radius within RADIUS_TOLERANCE_M of the target, which the settling closes.
        x, gap = min((lo, f_lo), (hi, f_hi), key=lambda end: abs(end[1]))
        if abs(gap) > RADIUS_TOLERANCE_M:
            r_lo, r_hi = sorted((f_lo + target, f_hi + target))
            which = "wall radius (axis to the outermost module's centreline)" if inside else "contact radius"
            raise PlacementError(
                f"{arg} = {diameter_m!r}: a {diameter_m * 100:.1f} cm {noun} needs a {which} of "
                f"{target * 100:.2f} cm, but with {module_length_m * 100:.1f} cm modules and {fixed} the reachable "
                f"range is {r_lo * 100:.2f}-{r_hi * 100:.2f} cm", **where)
    amp, nu_sol = shape(x)
    contact, fit = _wrap_geometry(gait, (phi, amp, nu_sol), module_length_m, inside)
    if fit.turns < MIN_WRAP_TURNS:
        raise PlacementError(
            f"{arg} = {diameter_m!r}: the chain would go only {fit.turns:.2f} times round a "
            f"{diameter_m * 100:.1f} cm {noun} ({what} solved, {fixed}): too wide for {n_joints + 1} links of "
            f"{module_length_m * 100:.1f} cm to wrap", **where)
    if abs(fit.pitch_m) < 2.0 * module_radius_m:
        raise PlacementError(
            f"{arg} = {diameter_m!r}: the helix that wraps a {diameter_m * 100:.1f} cm {noun} ({what} solved, "
            f"{fixed}) has a pitch of "
            f"{abs(fit.pitch_m) * 100:.2f} cm, under one module diameter ({2 * module_radius_m * 100:.2f} cm): "
            "its coils would overlap", **where)
    return PoleWrap(amplitude=float(amp), nu=float(nu_sol), phi=float(phi), contact_radius_m=contact,
                    pitch_m=fit.pitch_m, fit=fit, inside=inside)
