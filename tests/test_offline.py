"""Running the filter over recorded logs (CSV and .npz), as a user with a real robot would."""

import subprocess
import sys

import numpy as np
import pytest

from snake_gym.estimation import fit_gait, load_joint_log, run_ekf_on_log
from snake_gym.estimation.offline import OUTPUT_COLUMNS, main
from snake_gym.estimation.synthetic import rolling_helix
from snake_gym.gait import HelixGait, canonical_alpha, wrap_angle

GAIT = HelixGait(16)


@pytest.fixture
def log():
    return rolling_helix(GAIT, np.random.default_rng(11), duration_s=8.0)


def write_csv(path, t, theta, header=True):
    cols = ["t"] + [f"theta_{i}" for i in range(theta.shape[1])]
    np.savetxt(path, np.column_stack([t, theta]), delimiter=",", header=",".join(cols) if header else "",
               comments="")


def assert_tracks(result, log):
    late = log.t > 3.0
    assert np.abs(wrap_angle(result["phi"][late] - log.alpha[late, 0])).max() < 0.05
    assert np.abs(result["A"][late] - log.alpha[late, 1]).max() < 0.02
    assert np.abs(result["nu"][late] - log.alpha[late, 2]).max() < 0.01


def test_cli_on_csv_writes_estimates_that_track_the_truth(tmp_path, log, capsys):
    src, dst = tmp_path / "log.csv", tmp_path / "est.csv"
    write_csv(src, log.t, log.theta)
    assert main([str(src), "-o", str(dst)]) == 0  # no --alpha0: starts from a fit to the first row
    assert "mean NIS" in capsys.readouterr().out
    header = dst.read_text().splitlines()[0].split(",")
    assert header == list(OUTPUT_COLUMNS)
    table = np.loadtxt(dst, delimiter=",", skiprows=1)
    assert table.shape == (log.t.size, len(OUTPUT_COLUMNS))
    assert_tracks({name: table[:, i] for i, name in enumerate(OUTPUT_COLUMNS)}, log)


def test_npz_in_and_out_and_degrees(tmp_path, log):
    src, dst = tmp_path / "log.npz", tmp_path / "est.npz"
    np.savez(src, t=log.t, theta=np.rad2deg(log.theta))
    assert main([str(src), "-o", str(dst), "--deg", "--alpha0", "0", "1.1", "0.3", "--phi-rate0", "1"]) == 0
    with np.load(dst) as out:
        assert out["cov"].shape == (log.t.size, 6, 6)
        assert_tracks(dict(out), log)


def test_missing_rows_are_an_error_or_predicted_through(tmp_path, log):
    theta = log.theta.copy()
    theta[50, 4] = np.nan
    with pytest.raises(ValueError, match="row 50"):
        run_ekf_on_log(log.t, theta)
    result = run_ekf_on_log(log.t, theta, skip_bad_rows=True)
    assert result["updated"][50] == 0 and result["updated"].sum() == log.t.size - 1
    assert np.isnan(result["nis"][50]) and result["std_phi"][50] > result["std_phi"][49]
    assert_tracks(result, log)


def test_bad_logs_give_clear_errors(tmp_path, log, capsys):
    t = log.t.copy()
    t[20] = t[19]
    bad = tmp_path / "bad.csv"
    write_csv(bad, t, log.theta)
    with pytest.raises(ValueError, match="row 20 .* does not follow row 19"):
        load_joint_log(bad)
    assert main([str(bad), "-o", str(tmp_path / "x.csv")]) == 2
    assert "strictly increase" in capsys.readouterr().err
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("t,a,b,c,d\n0,1,2,3,4\n0.1,1,2,3\n")
    with pytest.raises(ValueError, match="ragged.csv:3: 4 columns"):
        load_joint_log(ragged)
    typo = tmp_path / "typo.csv"
    typo.write_text("0.0,1,2,x,4\n0.1,1,2,3,4\n")  # a bad first data row is not a header
    with pytest.raises(ValueError, match="typo.csv:1: not a number"):
        load_joint_log(typo)
    np.savez(tmp_path / "keys.npz", time=log.t, angles=log.theta)
    with pytest.raises(ValueError, match="needs arrays 't' and 'theta'"):
        load_joint_log(tmp_path / "keys.npz")
    with pytest.raises(ValueError, match="angle_unit"):
        load_joint_log(bad, angle_unit="grad")


def test_offline_estimation_runs_without_mujoco(tmp_path, log):
    src = tmp_path / "log.csv"
    write_csv(src, log.t[:40], log.theta[:40], header=False)
    code = ("import sys; sys.modules['mujoco'] = None\n"  # any `import mujoco` now raises ImportError
            "from snake_gym.estimation.offline import main\n"
            f"raise SystemExit(main([{str(src)!r}, '-o', {str(tmp_path / 'est.csv')!r}]))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "est.csv").exists()


def test_fit_gait_recovers_canonical_parameters():
    rng = np.random.default_rng(12)
    for _ in range(50):
        truth, _ = canonical_alpha([rng.uniform(0, 2 * np.pi), rng.uniform(0.4, 1.5), rng.uniform(-1.3, 1.3)])
        fit = fit_gait(GAIT, GAIT.angles(truth))
        assert fit.rms_rad < 1e-8
        np.testing.assert_allclose(GAIT.angles(fit.alpha), GAIT.angles(truth), atol=1e-7)
        assert fit.alpha[2] == pytest.approx(truth[2], abs=1e-7)
