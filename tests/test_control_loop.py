"""The one control loop: the command law, its flags, and the paper's controllers through the experiment code
and through an environment giving the same run."""

import gymnasium as gym
import numpy as np
import pytest

import snake_gym  # noqa: F401  (registers the environments)
from snake_gym.control_loop import GaitControlLoop, check_references, commanded_gait, end_steps
from snake_gym.controllers import CurvatureCompliance, OpenLoop, PositionCompliance
from snake_gym.experiments import climbing_sim, fell_at, rollout

EST = np.array([3.0, 1.1, 0.30])
PREV = np.array([2.5, 1.3, 0.35])
PLACED = np.array([0.0, 1.0, 0.35])


def test_the_command_law_adds_each_offset_to_its_reference():
    assert np.allclose(commanded_gait(EST, PREV, PLACED, 0.1, 0.05), [3.05, 1.2, 0.35])
    assert np.allclose(commanded_gait(EST, PREV, PLACED, 0.1, 0.05, phase_reference="command"), [2.55, 1.2, 0.35])
    assert np.allclose(commanded_gait(EST, PREV, PLACED, 0.1, 0.05, amplitude_reference="placement"),
                       [3.05, 1.1, 0.35])
    # nu is always the placement gait's, whatever the estimate says
    assert commanded_gait(EST, PREV, PLACED, -0.2, -0.3)[2] == PLACED[2]


@pytest.mark.parametrize("phase, amplitude", [("state", "estimate"), ("estimate", "command"), ("", "")])
def test_unknown_references_are_refused_by_name(phase, amplitude):
    with pytest.raises(ValueError, match="phase_reference" if phase not in ("estimate",) else "amplitude_reference"):
        check_references(phase, amplitude)
    with pytest.raises(ValueError):
        GaitControlLoop(climbing_sim(0.10), phase_reference=phase, amplitude_reference=amplitude)


def test_the_loop_flags_a_failed_filter_instead_of_raising(monkeypatch):
    loop = GaitControlLoop(climbing_sim(0.10))
    with pytest.raises(RuntimeError, match="reset"):
        loop.step(0.1, 0.05)
    est = loop.reset(seed=0)

    def broken(theta, dt):
        raise ValueError("not positive definite")

    monkeypatch.setattr(loop.ekf, "step", broken)
    step = loop.step(0.1, 0.05)
    assert step.estimator_failed and step.failed and not step.unstable and step.truth is None
    assert step.estimate is est
    # every field is this period's: the command sent, no fall claimed, no fault reported
    assert np.array_equal(step.alpha_cmd, loop.alpha_cmd) and step.alpha_cmd.shape == (3,)
    assert step.fell is False and step.unstable is False and step.estimator_failed is True
    assert (step.sample_dropped, step.estimator_reset, step.feedback_delay_periods, step.update_refused) == (
        False, False, 0, False)
    assert tuple(step.encoders_left_out) == ()


def test_many_loops_ended_together_are_each_loop_ended_alone_and_failures_stay_apart(monkeypatch):
    """end_steps: the loops' plain filter steps stacked (5 loops), one loop whose monitor refuses its reading
    failing alone, as its own end_step fails."""
    alone = [GaitControlLoop(climbing_sim(0.10)) for _ in range(5)]
    together = [GaitControlLoop(climbing_sim(0.10)) for _ in range(5)]
    for k, (a, b) in enumerate(zip(alone, together)):
        a.reset(seed=k)
        b.reset(seed=k)

    def refused(theta):
        raise ValueError("a reading the monitor cannot judge")

    for period in range(12):
        if period == 6:
            for loop in (alone[2], together[2]):
                monkeypatch.setattr(loop.encoder_monitor, "check_reading", refused)
        for a, b in zip(alone, together):
            a.begin_step(0.05, 0.05)
            b.begin_step(0.05, 0.05)
            a.sim.physics()
            b.sim.physics()
        mine = [a.end_step() for a in alone]
        ours = end_steps(together)
        for x, y in zip(mine, ours):
            assert x.estimator_failed == y.estimator_failed and x.fell == y.fell
            assert np.array_equal(x.estimate.cov, y.estimate.cov) and np.array_equal(x.alpha_cmd, y.alpha_cmd)
        assert ours[2].estimator_failed == (period >= 6) and not any(s.estimator_failed for s in ours[3:])


def test_the_loop_flags_diverged_physics():
    loop = GaitControlLoop(climbing_sim(0.10))
    loop.reset(seed=0)
    est = loop.estimate
    loop.sim.data.qvel[:] = np.nan
    step = loop.step(0.1, 0.05)
    assert step.unstable and step.failed and step.truth is None
    assert step.estimate is est and np.array_equal(step.alpha_cmd, loop.alpha_cmd)
    assert step.fell is False and step.unstable is True and step.estimator_failed is False


def test_a_nominal_period_reports_no_fault():
    loop = GaitControlLoop(climbing_sim(0.10))
    loop.reset(seed=0)
    for _ in range(3):
        step = loop.step(0.1, 0.05)
        assert (step.sample_dropped, step.estimator_reset, step.feedback_delay_periods, step.update_refused) == (
            False, False, 0, False)
        assert tuple(step.encoders_left_out) == () and step.estimate is loop.estimate
        assert step.unstable is False and step.estimator_failed is False and step.fell is False


def test_a_refused_update_keeps_exactly_the_prediction_from_the_prior(monkeypatch):
    """The divergence monitor refusing an update: the estimate is the prior carried one period forward, with its
    rates and covariance (what a filter reset at the prior and predicting gives), not the update."""
    from snake_gym.estimation.ekf import GaitEKF

    loop = GaitControlLoop(climbing_sim(0.10))
    loop.reset(seed=0)
    for _ in range(5):
        loop.step(0.1, 0.05)
    prior = loop.estimate
    monkeypatch.setattr(loop.divergence_monitor, "accept", lambda nis, n: False)
    step = loop.step(0.1, 0.05)
    assert step.update_refused and not step.failed
    reference = GaitEKF(loop.ekf.gait, lam=loop.ekf.lam, psi=loop.ekf.psi, sigma=loop.ekf.sigma)
    reference.reset(prior.alpha, prior.alpha_dot, P0=prior.cov)
    expected = reference.predict(loop.sim.config.control_dt_s)
    np.testing.assert_allclose(step.estimate.state, expected.state, rtol=0, atol=1e-12)
    np.testing.assert_allclose(step.estimate.cov, expected.cov, rtol=1e-12, atol=1e-15)
    assert np.any(prior.alpha_dot != 0)  # the rates carried are not zeros


def test_a_robot_that_lets_go_is_reported_fallen_by_the_experiment_code():
    # rho_A = -0.3 opens the coil: the robot slides down and lands; fell_at says when
    run = rollout(climbing_sim(0.10), CurvatureCompliance(rho_a=-0.3, phi_rate=0.0), 4.0, seed=0)
    assert run.fell.any() and not run.fell[0] and 0.0 < fell_at(run) < 4.0
    assert np.all(run.fell[np.argmax(run.fell):])  # once fallen, fallen
    assert np.isnan(fell_at(rollout(climbing_sim(0.10), PositionCompliance(), 2.0, seed=0)))


# The paper's three controllers as an environment's constant actions; the env's world is climbing_sim's.
# An action is float32, so the controllers get the offsets the env reads from it (within 1e-8 of the paper's).
CASES = {
    "IV-A": (lambda rho_a, rho_phi: CurvatureCompliance(rho_a, rho_phi / 0.05), dict(phase_reference="command")),
    "IV-B": (PositionCompliance, dict(phase_reference="estimate")),
    "open loop": (lambda rho_a, rho_phi: OpenLoop(rho_phi / 0.05, rho_a),
                  dict(phase_reference="command", amplitude_reference="placement")),
}


@pytest.mark.parametrize("name", list(CASES))
def test_experiment_code_and_environment_command_the_same_gait(name):
    make_controller, env_kwargs = CASES[name]
    seed, phi0 = 3, np.pi / 3
    env = gym.make("SnakeGym/PoleClimb-v2", start_phase=phi0, episode_duration=4.0, **env_kwargs)
    # The env seeds the simulator's encoder noise with the first draw of its np_random (start_phase is fixed,
    # so no phase is drawn before it).
    sim_seed = int(np.random.default_rng(seed).integers(2**63))
    sim = climbing_sim(0.10, phi0=phi0)
    assert sim.config == env.unwrapped.sim.config
    action = env.unwrapped.action_from_offsets(0.1, 0.05)  # IV-A and open loop: 1 rad/s at 20 Hz
    rho_a, rho_phi = env.unwrapped.offsets_from_action(action)
    assert abs(rho_a - 0.1) < 1e-8 and abs(rho_phi - 0.05) < 1e-8
    run = rollout(sim, make_controller(rho_a, rho_phi), 4.0, seed=sim_seed)

    env.reset(seed=seed)
    cmd, est, height = [], [], []
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        cmd.append(info["alpha_cmd"])
        est.append(env.unwrapped.ekf.estimate.alpha)
        height.append(info["com_height"])
    assert len(cmd) == len(run.t) == 80
    np.testing.assert_allclose(np.array(cmd), run.alpha_cmd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(est), run.alpha_est, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(height), run.com_height_m, rtol=0, atol=1e-12)
    if name == "open loop":  # a fixed amplitude: the command is the placement's plus rho_A at every step
        assert np.allclose(run.alpha_cmd[:, 1], sim.placement.amplitude + rho_a, rtol=0, atol=1e-12)
    else:
        assert np.ptp(run.alpha_cmd[:, 1]) > 1e-3


def test_the_robot_has_fallen_after_exactly_lost_grip_s_without_pole_contact(monkeypatch):
    # At the 50 ms period, LOST_GRIP_S = 0.25 s is 5 periods: 4 without contact are not a fall, the 5th is, and
    # a contact in between starts the count again.
    import dataclasses

    from snake_gym.control_loop import LOST_GRIP_S

    loop = GaitControlLoop(climbing_sim(0.10))
    loop.reset(seed=0)
    assert loop.sim.config.control_dt_s == 0.05 and LOST_GRIP_S == 0.25
    real = loop.sim.truth
    contacts = iter([0, 0, 0, 0, 3, 0, 0, 0, 0, 0])
    monkeypatch.setattr(loop.sim, "truth", lambda: dataclasses.replace(real(), n_pole_contacts=next(contacts),
                                                                       n_ground_contacts=0))
    fell = [loop.step(0.1, 0.05).fell for _ in range(10)]
    assert fell == [False] * 9 + [True]


def test_a_failed_filter_during_delayed_feedback_reports_the_delay_and_nothing_else(monkeypatch):
    # The failure path's record keeps each field in its place: a delay of 2 periods is the delay, not a reset.
    from snake_gym.sensor_faults import SensorFaults

    loop = GaitControlLoop(climbing_sim(0.10), sensor_faults=SensorFaults(latency_periods=2))
    loop.reset(seed=0)
    assert [loop.step(0.1, 0.05).feedback_delay_periods for _ in range(3)] == [1, 2, 2]  # the history fills

    def broken(*args, **kwargs):
        raise ValueError("not positive definite")

    monkeypatch.setattr(loop.ekf, "step", broken)
    step = loop.step(0.1, 0.05)
    assert step.estimator_failed
    assert step.feedback_delay_periods == 2
    assert step.estimator_reset is False and step.update_refused is False and step.sample_dropped is False


def test_a_loop_step_is_built_by_keyword_only():
    """Eleven fields, three call sites: positional construction once shifted fields unseen (issue 21)."""
    from snake_gym.control_loop import LoopStep

    with pytest.raises(TypeError):
        LoopStep(np.zeros(3), None, None, False, False, False)
    step = LoopStep(alpha_cmd=np.zeros(3), estimate=None, truth=None, fell=False, unstable=True, estimator_failed=False)
    assert step.failed and step.encoders_left_out == () and not step.update_refused
