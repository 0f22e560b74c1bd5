"""The human hand (snake_gym/hand.py) against known loads, and in the simulation."""

import mujoco
import numpy as np
import pytest

from snake_gym.hand import ARM_SLIDES, SLIP_ABOUT, SLIP_ALONG, HumanHand, hand_body_xml
from snake_gym.pole import PoleProfile
from snake_gym.sim import HoldConfig, SimConfig, SnakePoleSim

HAND = HumanHand()
MODULE_MASS, MODULE_RADIUS = 0.193, 0.0254


def held_free_module(hand=HAND):
    """A free module (no gravity) held by the hand, its grip fully closed; returns model, data, module id."""
    xml = (f'<mujoco><option timestep="0.0025" integrator="implicitfast" gravity="0 0 0"/><worldbody>'
           f'{hand_body_xml(hand, MODULE_MASS, MODULE_RADIUS)}'
           f'<body name="module"><freejoint/><geom type="capsule" fromto="0 0 0 0.065 0 0" size="{MODULE_RADIUS}" '
           f'mass="{MODULE_MASS}" contype="0" conaffinity="0"/></body></worldbody>'
           '<equality><weld body1="module" body2="hand_grip" relpose="0 0 0 1 0 0 0" solref="0.01 1" '
           'solimp="0.99 0.999 0.001"/></equality></mujoco>')
    m = mujoco.MjModel.from_xml_string(xml)
    m.body_pos[m.body("hand").id] = 0.0  # the shoulder where the module is (both at the origin)
    for name, limit in ((SLIP_ALONG, hand.axial_grip_n()), (SLIP_ABOUT, hand.twist_grip_nm(MODULE_RADIUS))):
        m.dof_frictionloss[m.jnt_dofadr[m.joint(name).id]] = limit
    d = mujoco.MjData(m)
    d.mocap_pos[0] = 0.0
    mujoco.mj_forward(m, d)
    return m, d, m.body("module").id


def load_at_slip_onset(wrench_index: int, limit: float, slip_joint: str, threshold: float) -> float:
    """Ramp a force (index 0-2) or torque (3-5) on the module slowly from 0 to 1.5 x ``limit``; return the load
    at which the slip joint has moved ``threshold`` from where it was when the ramp reached half the limit."""
    m, d, module = held_free_module()
    q = m.jnt_qposadr[m.joint(slip_joint).id]
    n = int(6.0 / m.opt.timestep)
    start = None
    for k in range(n):
        load = 1.5 * limit * k / n
        d.xfrc_applied[module, wrench_index] = load
        mujoco.mj_step(m, d)
        if start is None and load >= 0.5 * limit:
            start = d.qpos[q]
        if start is not None and abs(d.qpos[q] - start) > threshold:
            return load
    return float("inf")


def test_the_grip_slips_along_the_module_at_mu_times_the_squeeze():
    limit = HAND.axial_grip_n()
    assert limit == pytest.approx(0.8 * 100.0)
    assert load_at_slip_onset(0, limit, SLIP_ALONG, 0.002) == pytest.approx(limit, rel=0.10)


def test_the_grip_twists_about_the_module_at_mu_times_squeeze_times_radius():
    limit = HAND.twist_grip_nm(MODULE_RADIUS)
    assert limit == pytest.approx(0.8 * 100.0 * MODULE_RADIUS)
    assert load_at_slip_onset(3, limit, SLIP_ABOUT, 0.02) == pytest.approx(limit, rel=0.10)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_the_arm_gives_way_as_its_stiffness_says(axis):
    """A steady load the grip holds (30 N: under the 80 N it can hold along the module) moves the palm by
    load / stiffness, along every axis (across the module the grip's shape carries it)."""
    m, d, module = held_free_module()
    load = 30.0
    for k in range(int(4.0 / m.opt.timestep)):  # ramp over 1 s, then hold 3 s for the damped arm to settle
        d.xfrc_applied[module, axis] = load * min(1.0, k * m.opt.timestep / 1.0)
        mujoco.mj_step(m, d)
    palm = np.array([d.qpos[m.jnt_qposadr[m.joint(name).id]] for name in ARM_SLIDES])
    assert palm[axis] == pytest.approx(load / HAND.arm_stiffness_n_per_m, rel=0.05)
    assert abs(d.qpos[m.jnt_qposadr[m.joint(SLIP_ALONG).id]]) < 1e-3  # held, not slipping


def hand_sim(**hand):
    hold = HoldConfig(link=0, start_s=0.5, duration_s=1.0, grip="hand", hand=HumanHand(**hand))
    return SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10), hold=hold), seed=0)


def test_the_hand_closes_over_its_closing_time_and_lets_go():
    sim = hand_sim(close_time_s=0.3)
    sim.reset(seed=0)
    alpha = sim.placement.alpha + np.array([0.0, 0.1, 0.0])
    squeeze, held = [], []
    for _ in range(40):  # 2 s: hold from 0.5 to 1.5 s
        alpha[0] += 0.05
        sim.step(alpha)
        truth = sim.truth()
        squeeze.append(truth.hold_squeeze_n)
        held.append(sim.hand_closed)
    squeeze, held = np.array(squeeze), np.array(held)
    first = int(np.argmax(held))
    assert first == 10 and held[first:30].all() and not held[30:].any()
    # six 50 ms periods to close fully: 1/6, 2/6, ... of the 100 N squeeze, then steady; none before or after
    np.testing.assert_allclose(squeeze[first:first + 6], 100.0 * np.arange(1, 7) / 6)
    assert np.all(squeeze[first + 6:30] == 100.0) and not squeeze[:first].any() and not squeeze[30:].any()


def test_the_hand_reports_what_the_person_feels():
    """While held the arm's force and the palm's displacement agree with the arm's stiffness (and damping);
    the module slips or turns in the grip only within what the grip allows."""
    sim = hand_sim()
    sim.reset(seed=0)
    alpha = sim.placement.alpha + np.array([0.0, 0.1, 0.0])
    rows = []
    for _ in range(30):
        alpha[0] += 0.05
        sim.step(alpha)
        t = sim.truth()
        rows.append((sim.hand_closed, t.hold_force_n, t.arm_displacement_m, t.hold_twist_rad, t.hold_torque_nm))
    closed = [r for r in rows if r[0]]
    assert closed and all(r[1] > 0 for r in closed) and not any(r[1] for r in rows if not r[0])
    k = HumanHand().arm_stiffness_n_per_m
    late = closed[-5:]  # near steady: force about stiffness x displacement (damping adds a little)
    for _, force, moved, _, _ in late:
        assert force == pytest.approx(k * moved, rel=0.25)
    assert max(abs(r[3]) for r in closed) > 0.01  # the rolling robot turns in a 100 N grip


def test_the_vise_is_a_weld_to_a_fixed_point_and_has_no_hand():
    vise = SnakePoleSim(SimConfig(hold=HoldConfig(grip="vise")))
    hand = hand_sim()
    assert vise.model.nv == 6 + 16 and hand.model.nv == 6 + 16 + 3 + 3 + 2
    eq = vise.model.equality("hold")
    assert vise.model.eq_type[eq.id] == mujoco.mjtEq.mjEQ_WELD
    assert vise.model.body_mocapid[vise.model.eq_obj2id[eq.id]] >= 0  # welded straight to the mocap body
    assert not np.any(vise.model.dof_frictionloss) and not np.any(vise.model.jnt_stiffness)


def test_bad_hand_parameters_are_errors():
    with pytest.raises(ValueError, match="squeeze_n"):
        HumanHand(squeeze_n=-1.0)
    with pytest.raises(ValueError, match="arm_stiffness_n_per_m"):
        HumanHand(arm_stiffness_n_per_m=0.0)
    with pytest.raises(ValueError, match="skin_friction"):
        HumanHand(skin_friction=float("nan"))
    with pytest.raises(ValueError, match="grip"):
        HoldConfig(grip="glove")
