"""The inside of a pipe: its wall measured by ray casts, the helix that presses outward, the settle, and the
two signs that turn over inside (the press and the climb)."""

import warnings

import mujoco
import numpy as np
import pytest

from snake_gym.controllers import CurvatureCompliance
from snake_gym.experiments import climb_speed, rollout
from snake_gym.gait import HelixGait
from snake_gym.kinematics import PIPE_DIAMETER_RANGE_M, PIPE_GRIP_RANGE_M, forward_kinematics, helix_for_pipe, helix_for_pole
from snake_gym.pole import PIPE_STAVES, PipeProfile, PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.sim import SimConfig, SnakePoleSim

ROBOT = SnakeRobotConfig()


def bore_radius(profile: PipeProfile, heights, n_dirs=9):
    """Radius of the built bore at each height: rays cast from the axis outward (inf where a ray hits nothing)."""
    assets, geoms = profile.mjcf()
    xml = (f'<mujoco><default><default class="pole"><geom/></default></default><asset>{assets}</asset>'
           f'<worldbody>{geoms}</worldbody></mujoco>')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    out = []
    for z in heights:
        row = []
        for a in np.linspace(0, 2 * np.pi, n_dirs, endpoint=False) + 0.05:
            direction = np.array([np.cos(a), np.sin(a), 0.0])
            dist = mujoco.mj_ray(m, d, np.array([0.0, 0.0, z]), direction, None, 1, -1, np.zeros(1, np.int32))
            row.append(dist if dist >= 0 else np.inf)
        out.append(row)
    return np.array(out)


@pytest.mark.parametrize("profile", [
    PipeProfile.constant(0.26),
    PipeProfile.step(0.30, 0.24, 1.0),
    PipeProfile.step(0.24, 0.30, 1.0, shoulder_m=0.05),
    PipeProfile.taper(0.32, 0.24, 0.5, 1.5),
], ids=["constant", "narrowing", "widening", "taper"])
def test_built_bore_has_the_profile_diameter(profile):
    # (not exactly at a knot, where a horizontal ray grazes the seam between two pieces and may miss both)
    heights = np.array([0.1, 0.7, 0.99, 1.01, 1.0199, 1.0201, 1.03, 1.2, 1.45, 2.0])
    radii = bore_radius(profile, heights)
    expected = profile.diameter_at(heights)[:, None] / 2 * np.ones_like(radii)
    # A polygon of staves circumscribing the bore: never inside it, at most 1/cos(pi/N) - 1 out (0.86 % for 24).
    assert np.all(radii >= expected - 1e-6)
    np.testing.assert_array_less(radii, expected / np.cos(np.pi / PIPE_STAVES) + 1e-6)


def test_pipe_is_a_profile_of_its_own():
    pipe, pole = PipeProfile.constant(0.25), PoleProfile.constant(0.25)
    assert pipe != pole and pipe.inside and not pole.inside
    assert (pipe.press_sign, pipe.climb_sign, pole.press_sign, pole.climb_sign) == (-1, -1, 1, 1)
    assert isinstance(PipeProfile.step(0.3, 0.24, 1.0), PipeProfile)
    assets, geoms = PipeProfile.step(0.30, 0.24, 1.0).mjcf()
    types = [g.split('type="')[1].split('"')[0] for g in geoms.splitlines()]
    assert types == ["box"] * PIPE_STAVES + ["mesh"] * PIPE_STAVES + ["box"] * PIPE_STAVES
    assert all(g.split('name="')[1].startswith("pole_") for g in geoms.splitlines())  # counted as the wall


def test_pipe_helix_presses_outward_and_opens_as_the_amplitude_falls():
    wrap = helix_for_pipe(0.26, ROBOT.module_length_m, ROBOT.module_radius_m)
    assert wrap.inside and wrap.amplitude == pytest.approx(5 * wrap.nu, rel=1e-6)
    points, _ = forward_kinematics(HelixGait(ROBOT.n_joints).angles(wrap.alpha), ROBOT.module_length_m)
    outer = wrap.fit.distance_to_axis(points).max()
    assert outer == pytest.approx(0.13 - ROBOT.module_radius_m, abs=1e-6)  # the outermost module touches the wall
    opened = helix_for_pipe(0.28, ROBOT.module_length_m, ROBOT.module_radius_m, nu=wrap.nu)
    assert opened.amplitude < wrap.amplitude  # a wider bore at the same nu: a smaller amplitude (press_sign -1)
    # The pole's map puts the contact on the inside of the helix: the coil's closest module, a radius out.
    pole = helix_for_pole(0.10, ROBOT.module_length_m, ROBOT.module_radius_m)
    assert pole.contact_radius_m == pytest.approx(0.05 + ROBOT.module_radius_m, abs=1e-6) and not pole.inside


def test_pipe_diameter_range_is_what_the_map_reaches():
    low, high = PIPE_DIAMETER_RANGE_M
    phases = [k * np.pi / 12 for k in range(12)]
    for d in (low, (low + high) / 2, high):
        for phi in phases:
            helix_for_pipe(float(d), ROBOT.module_length_m, ROBOT.module_radius_m, phi=phi)
    for d, words in ((low - 0.005, "reachable range"), (high + 0.005, "times round")):
        with pytest.raises(ValueError, match=f"inner_diameter_m = {d!r}.*{words}"):
            for phi in phases:
                helix_for_pipe(d, ROBOT.module_length_m, ROBOT.module_radius_m, phi=phi)
    with pytest.raises(ValueError, match="inner_diameter_m"):
        helix_for_pipe(0.04, ROBOT.module_length_m, ROBOT.module_radius_m)
    with pytest.raises(ValueError, match="pipe"):
        SnakePoleSim(SimConfig(pole=PipeProfile.constant(0.18)))


@pytest.mark.parametrize("diameter", [PIPE_GRIP_RANGE_M[0], 0.29, PIPE_GRIP_RANGE_M[1]])
@pytest.mark.parametrize("phi0", [0.0, 5 * np.pi / 12, 11 * np.pi / 12])
def test_robot_settles_inside_and_grips(diameter, phi0):
    sim = SnakePoleSim(SimConfig(pole=PipeProfile.constant(diameter, 4.0), phi0=phi0), seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a slide beyond 2 cm would warn
        sim.reset()
    truth = sim.truth()
    assert sim.settle_drop_m < 0.02 and truth.n_pole_contacts >= 4 and truth.n_ground_contacts == 0
    assert truth.max_penetration_m < 0.003
    assert truth.com_radius_m < 0.03  # on the pipe's axis, inside it


def test_inside_a_pipe_the_signs_turn_over():
    """The same roll climbs a pole and descends a pipe; the law's climb_sign makes rho_phi > 0 climb in both,
    and press_sign makes rho_A > 0 press: without it (rho_A = 0) the robot climbs less."""
    def run(profile, rho_a, rate, **config):
        sim = SnakePoleSim(SimConfig(pole=profile, **config), seed=0)
        return climb_speed(rollout(sim, CurvatureCompliance(rho_a, rate), 6.0, seed=0), 2.0)

    pipe = PipeProfile.constant(0.30, 4.0)
    assert run(pipe, 0.1, 1.0) > 0.01  # climbs more than 1 cm/s
    # The raw gait: a positive phase rate (climb_sign undone) descends inside a pipe.
    sim = SnakePoleSim(SimConfig(pole=pipe), seed=0)
    sim.reset()
    z0, alpha = sim.truth().com_height_m, sim.placement.alpha
    for k in range(60):
        sim.step(alpha + [0.05 * (k + 1), -0.1, 0.0])
    assert sim.truth().com_height_m < z0 - 0.02
    assert run(pipe, 0.0, 1.0) < run(pipe, 0.1, 1.0) - 0.01
