"""The MuJoCo world: configuration errors, the model's units, placement, determinism and what it reports."""

import mujoco
import numpy as np
import pytest

from snake_gym.controllers import CurvatureCompliance
from snake_gym.experiments import TRANSITION_STEP_M, rollout, transition_sim
from snake_gym.pole import PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.sim import HoldConfig, SimConfig, SnakePoleSim, equality_wrench


@pytest.fixture(scope="module")
def sim():
    return SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10)), seed=0)


@pytest.mark.parametrize("make, match", [
    (lambda: PoleProfile.constant(-0.1), "diameters must be positive"),
    (lambda: PoleProfile.constant(float("nan")), "finite"),
    (lambda: PoleProfile.step(0.1, 0.05, 3.0), "inside the pole"),
    (lambda: SnakeRobotConfig(n_joints=3), "n_joints must be an integer >= 4"),
    (lambda: SnakeRobotConfig(module_radius_m=-0.01), "module_radius_m must be positive"),
    (lambda: SimConfig(physics_dt_s=0.004), "whole multiple"),
    # the ranges the environments also check, defined once in snake_gym.world
    (lambda: SimConfig(physics_dt_s=0.02, control_dt_s=0.04), r"physics_dt_s must be in \(0, 0.01\] s"),
    (lambda: SimConfig(control_dt_s=2.0), r"control_dt_s must be in \(0, 1\] s"),
    (lambda: SimConfig(encoder_noise_rad=0.3), r"encoder_noise_rad must be in \[0, 0.2\] rad"),
    (lambda: SimConfig(hold=HoldConfig(link=17)), "hold.link"),
    (lambda: HoldConfig(grip="loose"), "grip"),
    (lambda: SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.40))), "would go only 0.6. times round"),
    (lambda: SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.01))), "reachable range"),
    (lambda: SnakePoleSim(SimConfig(pole=PoleProfile.step(0.10, 0.05, 0.6))), "across a change of pole diameter"),
    (lambda: SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10, height_m=0.5))), "above the pole's top"),
])
def test_bad_configuration_is_a_clear_error_at_construction(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_model_is_built_in_radians_and_si_units(sim):
    m, robot = sim.model, sim.config.robot
    hinge = m.jnt_type == 3  # mjJNT_HINGE
    assert hinge.sum() == robot.n_joints
    np.testing.assert_allclose(m.jnt_range[hinge], [[-np.pi / 2, np.pi / 2]] * robot.n_joints)
    np.testing.assert_allclose(m.actuator_forcerange, [[-7.0, 7.0]] * robot.n_joints)
    np.testing.assert_allclose(m.dof_damping[6:], 7.0 / 2.2)
    assert m.body_subtreemass[m.body("link_0").id] == pytest.approx(16 * 0.205)
    assert m.opt.timestep == pytest.approx(0.0025)


def test_placement_wraps_the_pole_without_interpenetration():
    sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.075), settle_s=0.0), seed=0)
    sim.reset()
    truth = sim.truth()
    m, d = sim.model, sim.data
    pole = m.geom("pole_0").id
    gaps = np.array([mujoco.mj_geomDistance(m, d, m.geom(f"link_{i}").id, pole, 0.1, None) for i in range(17)])
    assert abs(gaps.min()) < 2e-4  # the closest link touches the pole; settling's squeeze closes the rest
    assert np.all(gaps > -2e-4) and gaps.max() < 0.015  # none inside it, all within 1.5 cm of it
    assert truth.max_penetration_m < 5e-4
    assert truth.com_radius_m < 0.02  # the helix axis is the pole axis
    np.testing.assert_allclose(truth.joint_angles_rad, sim.gait.angles(sim.placement.alpha), atol=1e-9)


def test_settling_is_calm_and_grips(sim):
    sim.reset(seed=1)
    truth = sim.truth()
    assert truth.kinetic_energy_j < 0.05  # no explosion
    assert truth.max_penetration_m < 3e-3
    assert truth.n_pole_contacts >= 6
    # Squeezing: friction (mu = 1) on the normal force must carry the weight, or it would slide.
    assert truth.contact_normal_force_n * sim.config.robot.friction > sim.config.robot.total_mass_kg * 9.81


@pytest.mark.parametrize("diameter", [0.05, 0.075, 0.10, 0.15])
def test_the_robot_grips_from_every_placement_phase(diameter):
    # Placed at any temporal position, squeezed with its weight carried, then let go: it must hold on.
    for phi0 in np.linspace(0, np.pi, 6, endpoint=False) + 0.3:  # the motion repeats with period pi in phi0
        sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(diameter), phi0=phi0), seed=0)
        sim.reset()
        assert sim.settle_drop_m < 0.005, (diameter, phi0)
        assert sim.truth().n_pole_contacts >= 6


def test_a_placement_that_does_not_grip_warns():
    sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.05), phi0=2.1, settle_squeeze_rad=0.1), seed=0)
    with pytest.warns(RuntimeWarning, match="does not grip"):
        sim.reset()
    assert sim.settle_drop_m > 0.1


def test_same_seed_same_run_and_noise_is_seeded():
    runs = []
    for seed in (3, 3, 4):
        sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10), settle_s=0.2), seed=0)
        thetas = [sim.reset(seed=seed)]
        alpha = sim.placement.alpha + [0.0, 0.1, 0.0]
        for k in range(10):
            alpha[0] += 0.05
            thetas.append(sim.step(alpha))
        runs.append(np.array(thetas))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.abs(runs[0] - runs[2]).max() > 1e-4


def test_encoder_noise_has_the_configured_spread(sim):
    sim.reset(seed=5)
    err = np.array([sim.measure() - sim.truth().joint_angles_rad for _ in range(400)])
    assert err.std() == pytest.approx(sim.config.encoder_noise_rad, rel=0.05)
    assert abs(err.mean()) < 1e-3


def test_nothing_but_contacts_servos_gravity_and_the_hand_acts_on_the_robot(sim):
    m = sim.model
    sim.reset(seed=0)
    np.testing.assert_allclose(m.opt.gravity, [0, 0, -9.81])  # restored after the weightless half of settling
    assert m.opt.density == 0 and m.opt.viscosity == 0 and not np.any(m.opt.wind)  # no fluid forces
    assert not np.any(m.body_gravcomp) and not np.any(m.jnt_stiffness)  # no lift, no springs
    assert m.nu == sim.config.robot.n_joints and np.all(m.actuator_trntype == 0)  # only the joint servos
    sim.reset(seed=0)
    alpha = sim.placement.alpha + [0.0, 0.1, 0.0]
    for _ in range(20):
        alpha[0] += 0.05
        sim.step(alpha)
    assert not np.any(sim.data.xfrc_applied) and not np.any(sim.data.qfrc_applied)
    # The free joint gets no actuator force: the servos act only on the hinges.
    assert not np.any(sim.data.qfrc_actuator[:6])


def test_commands_are_validated_and_clipped_to_the_joint_range(sim):
    sim.reset(seed=0)
    with pytest.raises(ValueError, match="exactly one"):
        sim.step()
    with pytest.raises(ValueError, match="shape"):
        sim.step(joint_command=np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        sim.step(joint_command=np.full(16, np.nan))
    sim.step(joint_command=np.full(16, 3.0))
    np.testing.assert_allclose(sim.data.ctrl, np.pi / 2)


@pytest.mark.parametrize("grip", ["vise", "translation"])
def test_hold_pins_the_link_and_reports_its_force(grip):
    cfg = SimConfig(pole=PoleProfile.constant(0.10),
                    hold=HoldConfig(link=0, start_s=0.2, duration_s=0.5, grip=grip))
    sim = SnakePoleSim(cfg, seed=0)
    sim.reset()
    alpha = sim.placement.alpha + [0.0, 0.1, 0.0]
    forces, torques, slips = [], [], []
    # Period k (1-based) starts at (k - 1) * 50 ms: the hand acts in the periods starting in [0.2, 0.7) s.
    held = np.array([0.2 - 1e-9 <= (k - 1) * 0.05 < 0.7 - 1e-9 for k in range(1, 21)])
    for _ in range(20):
        alpha[0] += 0.05
        sim.step(alpha)
        truth = sim.truth()
        forces.append(truth.hold_force_n)
        torques.append(truth.hold_torque_nm)
        slips.append(truth.hold_displacement_m)
    forces, torques, slips = map(np.array, (forces, torques, slips))
    assert held.sum() == 10  # 0.5 s of 50 ms periods: the clock does not drift
    assert np.all(forces[~held] == 0) and np.all(forces[held] > 0)
    assert slips[held].max() < 1e-3  # a firm grip
    if grip == "vise":
        assert np.all(torques[held] > 0)
    else:
        assert np.all(torques < 1e-6)  # a ball joint transmits no torque


@pytest.mark.parametrize("kind", ["weld", "connect"])
def test_equality_wrench_recovers_a_known_load(kind):
    # A rotated free box with a second body on a ball joint, held by a hand and loaded by a known force and
    # torque at its centre: the hand's wrench must cancel the load, about whatever point it is asked for.
    hold = ('<weld body1="box" body2="hand" anchor="0 0 0" relpose="0 0 0 1 0 0 0" solref="0.01 1"/>'
            if kind == "weld" else '<connect body1="box" body2="hand" anchor="0 0 0" solref="0.01 1"/>')
    xml = f"""<mujoco><option gravity="0 0 0"/><worldbody>
      <body name="hand" mocap="true" pos="0.1 0.2 0.3" euler="0.4 -0.3 1.1"/>
      <body name="box" pos="0.1 0.2 0.3" euler="0.4 -0.3 1.1"><freejoint/>
        <geom type="box" size="0.05 0.03 0.02" mass="0.5"/>
        <body name="tail" pos="0.08 0 0"><joint type="ball" damping="0.1"/>
          <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" mass="0.2"/></body>
      </body></worldbody><equality>{hold}</equality></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    if kind == "connect":
        m.eq_data[0, 3:6] = 0.0  # the box's origin, in the hand's frame, which starts on the box's
    d = mujoco.MjData(m)
    box = m.body("box").id
    force = np.array([3.0, -2.0, 5.0])
    torque = np.array([0.4, 0.7, -0.2]) if kind == "weld" else np.zeros(3)  # a ball joint holds no torque
    d.xfrc_applied[box] = np.r_[force, torque]  # at the box's centre, which is its frame's origin
    mujoco.mj_step(m, d, nstep=3000)
    centre = d.xpos[box].copy()
    got_force, got_torque = equality_wrench(m, d, 0, centre)
    np.testing.assert_allclose(got_force, -force, atol=2e-3)
    np.testing.assert_allclose(got_torque, -torque, atol=2e-3)
    # About another point the same wrench has the moment of its force added.
    point = centre + d.xmat[box].reshape(3, 3) @ np.array([0.02, -0.01, 0.015])
    _, about_point = equality_wrench(m, d, 0, point)
    np.testing.assert_allclose(about_point, -torque + np.cross(centre - point, -force), atol=2e-3)


def test_feedback_latency_reports_the_angles_of_that_long_ago():
    """With 10 ms latency a 50 ms period reports the angles at 40 ms: those a 40 ms period ends with."""
    common = dict(pole=PoleProfile.constant(0.10), encoder_noise_rad=0.0, settle_s=0.2)
    late = SnakePoleSim(SimConfig(control_dt_s=0.05, feedback_latency_s=0.01, **common), seed=0)
    early = SnakePoleSim(SimConfig(control_dt_s=0.04, **common), seed=0)
    late.reset()
    early.reset()
    command = late.placement.alpha + [0.5, 0.1, 0.0]  # a sudden command: the joints move fast
    theta_late, theta_early = late.step(command), early.step(command)
    np.testing.assert_array_equal(theta_late, theta_early)
    assert np.abs(late.truth().joint_angles_rad - theta_late).max() > 1e-3
    with pytest.raises(ValueError, match="feedback_latency_s"):
        SimConfig(control_dt_s=0.05, feedback_latency_s=0.05)


def test_reset_can_re_place_the_robot_at_another_phase():
    sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10), settle_s=0.0), seed=0)
    first = sim.reset(phi0=0.0)
    fresh = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10), settle_s=0.0, phi0=1.0), seed=0)
    np.testing.assert_array_equal(sim.reset(seed=0, phi0=1.0), fresh.reset(seed=0))
    np.testing.assert_array_equal(sim.data.qpos, fresh.data.qpos)
    assert sim.placement.phi == 1.0 and not np.array_equal(first, sim.measure())
    with pytest.raises(ValueError, match="phi0"):
        sim.reset(phi0=float("nan"))
    assert sim.placement.phi == 1.0


def _contact_record(sim, n_steps=60):
    """Per control step: centre-of-mass height, pole contact count and summed normal force, deepest penetration."""
    sim.reset(seed=0)
    alpha = sim.placement.alpha + np.array([0.0, 0.1, 0.0])
    rows = []
    for _ in range(n_steps):
        alpha[0] += 0.05  # the paper's open-loop 1 rad/s
        sim.step(alpha)
        t = sim.truth()
        rows.append((t.com_height_m, t.n_pole_contacts, t.contact_normal_force_n, t.max_penetration_m))
    return np.array(rows)


def test_capsule_and_cylinder_poles_give_the_same_contacts():
    """The capsule pole is the cylinder pole's solid (tests/test_pole.py); here its contacts.  The two colliders
    find the same contacts to within micrometres of depth, so a link that only grazes the pole (depth near 0)
    may count in one and not the other, and the runs drift apart by a fraction of a millimetre: the climb, the
    contact count and the squeeze agree to the tolerances below over 3 s (probes/physics_settings.py: whole
    runs agree to 5 digits in climb speed and 0.65 % in median contact force)."""
    runs = [_contact_record(SnakePoleSim(SimConfig(pole_primitive=p), seed=0)) for p in ("capsule", "cylinder")]
    (capsule_z, capsule_n, capsule_f, capsule_pen), (cyl_z, cyl_n, cyl_f, cyl_pen) = (r.T for r in runs)
    np.testing.assert_allclose(capsule_z, cyl_z, atol=2e-4)  # height within 0.2 mm at every step
    assert capsule_z[-1] - capsule_z[0] > 0.05  # and it did climb
    assert np.all(np.abs(capsule_n - cyl_n) <= 1)  # at most one grazing contact more or less
    assert abs(capsule_n.mean() - cyl_n.mean()) < 0.05 * cyl_n.mean()
    assert abs(capsule_f.mean() - cyl_f.mean()) < 0.03 * cyl_f.mean()  # squeeze (N), averaged over the run
    np.testing.assert_allclose(capsule_pen, cyl_pen, atol=5e-5)  # deepest penetration within 0.05 mm


def test_capsule_and_cylinder_poles_pass_a_narrowing_step_alike():
    """Through the 10 -> 5 cm step, where the capsule pole has a cylinder end piece under the shoulder (two
    more junctions than the cylinder pole): the same climb, 40 s of curvature compliance."""
    final = []
    for p in ("capsule", "cylinder"):
        run = rollout(transition_sim(pole_primitive=p), CurvatureCompliance(0.1, 1.0), 40.0, seed=0)
        final.append(run.com_height_m[-1])
    assert final[1] > TRANSITION_STEP_M + 0.5  # it passed the step
    assert final[0] == pytest.approx(final[1], rel=0.01)


def test_a_cached_reset_gives_the_same_episode_as_settling_afresh():
    hold = HoldConfig(link=0, start_s=0.5, duration_s=0.5)
    fresh = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10), hold=hold), seed=0)
    fresh.cache_settled = False
    cached = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10), hold=hold), seed=0)
    cached.reset(seed=5)  # fills the cache at this phase
    for phase in (0.0, np.pi / 3):  # the second is a new phase: settled, then remembered
        runs = []
        for s in (fresh, cached, cached):  # the second cached run restores what the first one stored
            s.reset(phi0=phase)  # re-placed here; _contact_record resets again, at this phase
            runs.append(_contact_record(s, 30))
        np.testing.assert_array_equal(runs[0], runs[1])
        np.testing.assert_array_equal(runs[0], runs[2])
    assert len(cached._settled) == 2 and not fresh._settled
    # Restoring really skips the settle: MuJoCo's step counter after a reset is the settle's 400 steps, or 0.
    settle_steps = int(round(1.0 / fresh.config.physics_dt_s))
    cached.forget_settled()
    cached.reset(seed=0)  # forgotten: settles again
    assert cached.data.timer[mujoco.mjtTimer.mjTIMER_STEP].number == settle_steps
    cached.reset(seed=0)
    assert cached.data.timer[mujoco.mjtTimer.mjTIMER_STEP].number == 0
    fresh.reset(seed=0)
    assert fresh.data.timer[mujoco.mjtTimer.mjTIMER_STEP].number == settle_steps


def test_truth_sorts_contacts_as_mujoco_reports_them(sim):
    """truth() reads contacts in bulk; here one at a time, with mj_contactForce and the geoms' names."""
    sim.reset(seed=0)
    alpha = sim.placement.alpha + np.array([0.0, 0.1, 0.0])
    m, d = sim.model, sim.data
    for _ in range(10):
        alpha[0] += 0.05
        sim.step(alpha)
        force, normal, n_pole, deepest = np.zeros(6), 0.0, 0, 0.0
        for i in range(d.ncon):
            names = {m.geom(d.contact[i].geom1).name, m.geom(d.contact[i].geom2).name}
            if any(n.startswith("link_") for n in names):
                deepest = max(deepest, -d.contact[i].dist)
                if any(n.startswith("pole_") for n in names):
                    mujoco.mj_contactForce(m, d, i, force)
                    normal += force[0]
                    n_pole += 1
        truth = sim.truth()
        assert truth.n_pole_contacts == n_pole >= 4 and truth.n_ground_contacts == 0
        assert truth.contact_normal_force_n == pytest.approx(normal, rel=1e-12)
        assert truth.max_penetration_m == pytest.approx(deepest, rel=1e-12)


def test_the_placement_is_geometry_a_world_need_not_be_built_for():
    from snake_gym.gait import HelixGait
    from snake_gym.placement import place_on_pole

    config = SimConfig(pole=PoleProfile.constant(0.075), start_height_m=0.3)
    placed = place_on_pole(config, HelixGait(config.robot.n_joints), 0.7)
    assert placed.span_m[0] == pytest.approx(0.3 + config.robot.module_radius_m) and placed.span_m[1] > placed.span_m[0]
    assert np.linalg.norm(placed.head_quat) == pytest.approx(1.0) and placed.wrap.phi == 0.7
    sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.075), start_height_m=0.3, phi0=0.7))
    assert sim.placement == placed.wrap and sim.placement_span_m == placed.span_m  # what the simulator uses
    with pytest.raises(ValueError, match="phi0 must be finite"):
        place_on_pole(config, HelixGait(16), float("nan"))
    with pytest.raises(ValueError, match="above the pole's top"):
        place_on_pole(SimConfig(pole=PoleProfile.constant(0.075, height_m=0.5)), HelixGait(16), 0.0)
