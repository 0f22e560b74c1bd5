"""The paper's experiments on the default robot: these fail if the robot does not climb for the paper's reasons.

Thresholds sit well inside what the runs measure (measured values in docs/paper.md, from
``scripts/paper_experiments.py``), and each claim has its counterpart that must fail: no squeeze, no grip;
open-loop phase, no halt.
"""

import numpy as np
import pytest

from snake_gym.controllers import CurvatureCompliance, OpenLoop, PositionCompliance
from snake_gym.experiments import (
    HOLD_DURATION_S,
    HOLD_START_S,
    PAPER_POLE_DIAMETERS_M,
    TRANSITION_NU,
    TRANSITION_STEP_M,
    climb_speed,
    climbing_sim,
    hold_sim,
    phase_rate,
    rollout,
    transition_sim,
)
from snake_gym.gait import wrap_angle
from snake_gym.kinematics import helix_for_pole
from snake_gym.sim import SimConfig

CLIMB_S = 8.0


@pytest.mark.parametrize("diameter", PAPER_POLE_DIAMETERS_M)
def test_curvature_compliance_climbs_and_needs_its_squeeze(diameter):
    sim = climbing_sim(diameter)
    run = rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=1.0), CLIMB_S, seed=0)
    speed = climb_speed(run, 2.0)
    assert speed > 0.02, f"{diameter} m pole: climbed at {speed * 100:.2f} cm/s"
    assert run.max_penetration_m.max() < 0.005
    # With rho_A = 0 the shape only follows the world: no squeeze, no grip, it slides down the pole.
    loose = rollout(sim, CurvatureCompliance(rho_a=0.0, phi_rate=1.0), CLIMB_S, seed=0)
    assert loose.com_height_m[-1] < loose.com_height_m[0] - 0.15


def test_phase_rate_sign_picks_up_or_down():
    sim = climbing_sim(0.10)
    down = rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=-1.0), 6.0, seed=0)
    assert climb_speed(down, 2.0) < -0.02


def test_grip_creep_is_small_against_the_climbing_speed():
    sim = climbing_sim(0.10)
    still = rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=0.0), 10.0, seed=0)
    creep = climb_speed(still, 2.0)
    climb = climb_speed(rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=1.0), CLIMB_S, seed=0), 2.0)
    assert abs(creep) < 0.0005  # m/s
    assert abs(creep) < 0.02 * climb


@pytest.mark.parametrize("profile", ["step", "taper"])
def test_narrowing_is_climbed_and_amplitude_rises_by_itself(profile):
    sim = transition_sim(0.10, 0.05, profile=profile)
    run = rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=1.0), 40.0, seed=0)
    assert sim.placement_span_m[1] < TRANSITION_STEP_M  # it starts wholly on the 10 cm pole
    assert run.com_height_m[-1] > 1.5  # the whole body is past the change, which starts at 1.15 m
    assert climb_speed(run, 30.0, 40.0) > 0.02  # still climbing, on the 5 cm pole
    start_amp = np.mean(run.alpha_est[(run.t > 1) & (run.t < 5), 1])
    end_amp = np.mean(run.alpha_est[run.t > 35, 1])
    narrow = helix_for_pole(0.05, sim.config.robot.module_length_m, sim.config.robot.module_radius_m,
                            nu=TRANSITION_NU)
    assert end_amp - start_amp > 0.4
    assert end_amp == pytest.approx(narrow.amplitude, abs=0.12)
    assert sim.config.pole.diameter_at(run.com_height_m[-1]) == pytest.approx(0.05)
    # The command rides rho_A above the estimate it was computed from (paper Fig. 5): true by the
    # controller's definition, checked here so that the rollout's record is known to pair them right.
    np.testing.assert_allclose(run.alpha_cmd[1:, 1] - run.alpha_est[:-1, 1], 0.1, atol=1e-12)


def test_widening_step_is_not_reliably_climbed():
    # A documented limit, as in the paper (its 5 -> 10 cm climb used a richer gait, Fig. 1): squeezing cannot
    # open the coil over the shoulder.  In a sweep of six placement phases k pi/6 only phi0 = 0 got through
    # (docs/paper.md's three starts k pi/3: one); from these two it climbs onto the shoulder and falls back to the
    # ground.  If the physics improves so that it passes, update docs/paper.md's account and this test.
    for phi0 in (np.pi / 2, 5 * np.pi / 6):
        sim = transition_sim(0.05, 0.10, phi0=phi0)
        run = rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=1.0), 40.0, seed=0)
        assert run.com_height_m.max() > TRANSITION_STEP_M  # it does reach the shoulder...
        assert run.com_height_m[-1] < 0.3  # ...and ends on the ground


@pytest.fixture(scope="module")
def hold_runs():
    sim = hold_sim(0.10)
    duration = HOLD_START_S + HOLD_DURATION_S + 5.0
    return {name: rollout(sim, controller, duration, seed=0) for name, controller in [
        ("position", PositionCompliance(rho_a=0.1, rho_phi=0.05)),
        ("open_loop", OpenLoop(phi_rate=1.0, rho_a=0.1)),
        ("curvature", CurvatureCompliance(rho_a=0.1, phi_rate=1.0)),
    ]}


def test_position_compliance_halts_while_held_and_resumes(hold_runs):
    run = hold_runs["position"]
    t0, t1 = HOLD_START_S, HOLD_START_S + HOLD_DURATION_S
    free_rate = phase_rate(run, 1.0, t0)
    assert free_rate > 0.2
    assert abs(phase_rate(run, t0 + 0.5, t1)) < 0.1 * free_rate  # comes to a halt
    held = (run.t >= t0) & (run.t < t1)
    z = run.com_height_m[held]
    assert np.ptp(z) < 0.01  # tiny displacement
    force = run.hold_force_n[held]
    assert force.max() < 300  # bounded...
    assert np.mean(force[-10:]) < 1.2 * np.mean(force[-30:-20])  # ...and settled, not growing
    assert climb_speed(run, t1 + 1.0) > 0.01  # resumes once released


def test_open_loop_phase_fights_the_hand_and_falls(hold_runs):
    pos = hold_runs["position"]
    for name in ("open_loop", "curvature"):
        run = hold_runs[name]
        assert run.hold_force_n.max() > 2 * pos.hold_force_n.max(), name  # pulls far harder on the hand...
        assert run.com_height_m[-1] < run.com_height_m[0] - 0.2, name  # ...unwinds, and falls off the pole


def test_ekf_tracks_the_true_shape_in_simulation():
    sim = climbing_sim(0.10)
    run = rollout(sim, CurvatureCompliance(rho_a=0.1, phi_rate=1.0), 6.0, seed=0, fit_every=3)
    ok = ~np.isnan(run.alpha_fit[:, 0]) & (run.t > 1.0)
    err = run.alpha_est[ok] - run.alpha_fit[ok]
    err[:, 0] = wrap_angle(err[:, 0])
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert rms[0] < 0.02 and rms[1] < 0.01 and rms[2] < 0.003


def test_physics_step_is_converged():
    """The default step against a 1 ms reference, under both paper controllers (the speed issue's limit is 2 %;
    ``probes/physics_settings.py`` measures it over three starts)."""
    for controller in (CurvatureCompliance(rho_a=0.1, phi_rate=1.0), PositionCompliance(0.1, 0.05)):
        speeds = []
        for dt in (SimConfig().physics_dt_s, 0.001):
            sim = climbing_sim(0.10, physics_dt_s=dt)
            speeds.append(climb_speed(rollout(sim, controller, CLIMB_S, seed=0), 2.0))
        assert speeds[0] > 0.01
        assert abs(speeds[1] - speeds[0]) < 0.02 * speeds[1]
