"""The eocal Python module: the paper example, arrays = file, errors, the GIL, JSON round trip."""
import csv
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import eocal

DATA = os.environ.get("EOCAL_TEST_DATA_DIR",
                      os.path.join(os.path.dirname(__file__), "..", "data"))
PAPER = os.path.join(DATA, "paper_example.csv")
# The paper's truth (tests/data/paper_example.csv's header): Rx(-0.4) Ry(-0.5) Rz(-6).
PAPER_EULER = (-0.3455606, -0.5390615, -5.9966290)


def test_paper_example_through_python():
    obs = eocal.read_observations(PAPER, azimuth="x_ccw")
    assert len(obs) == 3 and obs.azimuth == "x_ccw"
    result = eocal.paper_flow(obs, paper_tolerance_deg=1e-10)
    cal = result.calibration
    assert result.converged
    np.testing.assert_allclose(cal.euler_deg, PAPER_EULER, atol=1e-6)
    np.testing.assert_allclose(cal.T, [-0.1, -0.2, -0.3], atol=1e-7)
    assert cal.pitch_offset_deg == pytest.approx(-0.3, abs=1e-8)
    assert cal.R.shape == (3, 3)
    np.testing.assert_allclose(cal.R @ cal.R.T, np.eye(3), atol=1e-12)
    # The refinement from the closed form reaches the same 7 parameters.
    refined = eocal.refine(obs, loss="none").calibration
    np.testing.assert_allclose(refined.euler_deg, PAPER_EULER, atol=1e-6)
    assert refined.pitch_offset_deg == pytest.approx(-0.3, abs=1e-6)


def _read_columns(path):
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k != "id"}, \
        [r["id"] for r in rows]


def test_arrays_in_equal_file_in(tmp_path):
    obs, truth, _ = eocal.simulate(num_targets=200, outlier_fraction=0.05, seed=7)
    path = tmp_path / "s.csv"
    # A file with the same numbers as the arrays.
    with open(path, "w") as f:
        f.write("id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,ref_az_deg,ref_el_deg,ref_range_m\n")
        t = obs.target_in_local
        rng = np.linalg.norm(t, axis=1)
        az = np.degrees(np.arctan2(t[:, 0], t[:, 1])) % 360
        el = np.degrees(np.arcsin(t[:, 2] / rng))
        for i in range(len(obs)):
            f.write("%s,%r,%r,%r,%r,%r,%r\n" % (obs.id[i] or "o%d" % i, obs.gimbal_az_deg[i],
                                                 obs.gimbal_el_deg[i], obs.gimbal_range_m[i],
                                                 az[i], el[i], rng[i]))
    columns, ids = _read_columns(path)
    from_arrays = eocal.Observations(**columns, id=ids)
    from_file = eocal.read_observations(str(path))
    np.testing.assert_array_equal(from_arrays.target_in_local, from_file.target_in_local)
    a = eocal.refine(from_arrays)
    b = eocal.refine(from_file)
    np.testing.assert_array_equal(a.calibration.R, b.calibration.R)
    np.testing.assert_array_equal(a.calibration.T, b.calibration.T)
    np.testing.assert_array_equal(a.outliers, b.outliers)
    # And the estimate is near the truth.
    np.testing.assert_allclose(a.calibration.euler_deg, truth.euler_deg, atol=3e-3)


def test_result_contents():
    obs, truth, outlier = eocal.simulate(num_targets=300, outlier_fraction=0.05, seed=3)
    r = eocal.refine(obs, terms=["RC"], fix=["tz"])
    assert set(r.sigma) == {"roll_arcsec", "pitch_arcsec", "yaw_arcsec", "tx_m", "ty_m", "tz_m",
                            "pitch_offset_arcsec", "RC_m"}
    assert r.sigma["tz_m"] is None and "fixed" in r.sigma_reason["tz_m"]
    assert r.sigma["roll_arcsec"] > 0
    # Every fitted quantity, named: the 7 parameters and RC.
    assert r.parameter_names == ["roll", "pitch", "yaw", "tx", "ty", "tz", "pitch_offset", "RC"]
    assert r.parameter_units == ["deg", "deg", "deg", "m", "m", "m", "deg", "m"]
    assert r.covariance.shape == (8, 8) and r.correlation.shape == (8, 8)
    # The sigmas are the covariance's diagonal, in the keys' units.
    assert r.sigma["roll_arcsec"] == pytest.approx(np.sqrt(r.covariance[0, 0]) * 3600, rel=1e-9)
    assert r.sigma["RC_m"] == pytest.approx(np.sqrt(r.covariance[7, 7]), rel=1e-9)
    assert np.isnan(r.covariance[5, 5])  # tz held
    assert r.residual_az_deg.shape == (300,) and r.outliers.dtype == bool
    # The planted outliers are found.
    assert np.count_nonzero(r.outliers & outlier) >= 0.9 * np.count_nonzero(outlier)
    assert r.num_outliers == np.count_nonzero(r.outliers)
    assert "RC" in r.calibration.terms or r.calibration.terms == {}
    assert "converged" in r.full.lower() or r.full
    assert r.usable and r.converged


def test_errors_carry_the_location(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\n1,2,3,4\n5,x,7,8\n")
    with pytest.raises(eocal.Error) as e:
        eocal.read_observations(str(bad))
    assert e.value.file == str(bad) and e.value.line == 3 and e.value.column == 3
    assert "not a number" in e.value.message and e.value.hint
    assert str(bad) + ":3:3:" in str(e.value)
    with pytest.raises(eocal.Error) as e:
        eocal.Observations([1, 2, 3], [1, 2, 95], ref_az_deg=[1, 2, 3], ref_el_deg=[1, 2, 3])
    assert e.value.line == 3 and "gimbal_el_deg" in e.value.message
    with pytest.raises(eocal.Error, match="has 2 values"):
        eocal.Observations([1, 2, 3], [1, 2], ref_az_deg=[1, 2, 3], ref_el_deg=[1, 2, 3])
    obs, _, _ = eocal.simulate(num_targets=20)
    with pytest.raises(eocal.Error, match="no keyword 'sigma_arcsek'"):
        eocal.refine(obs, sigma_arcsek=3)
    with pytest.raises(eocal.Error, match="unknown term"):
        eocal.refine(obs, terms=["XX"])
    with pytest.raises(eocal.Error, match="TPOINT|IA"):
        eocal.refine(obs, terms=["IA"])
    # The keywords' names in the errors; threads as the CLI's --threads (0: every core).
    with pytest.raises(eocal.Error, match=r"threads must be in \[0, 256\]"):
        eocal.refine(obs, threads=-1)
    with pytest.raises(eocal.Error, match="sigma_range_m must be > 0"):
        eocal.refine(obs, sigma_range_m=0)
    assert eocal.refine(obs, threads=0).converged
    with pytest.raises(eocal.Error, match="no effect with loss='none'"):
        eocal.refine(obs, loss="none", loss_scale_arcsec=3)


def test_python_runs_while_a_solve_runs():
    # With the GIL held by the solve, this thread could not count at all until it returned.
    big = eocal.simulate(num_targets=200000, outlier_fraction=0.05, seed=1)[0]
    done = threading.Event()
    worker = threading.Thread(target=lambda: (eocal.refine(big, residuals=False), done.set()))
    count = 0
    worker.start()
    while not done.is_set():
        count += 1
    worker.join()
    assert count > 10000, count


def test_two_threads_refine_in_parallel():
    # Overlap, not a timing ratio: the second solve starts while the first is still inside its
    # solve. The second thread waits until the first has entered refine() (plus a 5 ms pause in
    # which the first reaches the solve, which takes 0.1-0.2 s); were the GIL held during a solve, the second thread could not
    # run again, nor start its own, until the first had returned.
    surveys = [eocal.simulate(num_targets=200000, outlier_fraction=0.05, seed=s)[0]
               for s in (1, 2)]
    entered = threading.Event()
    spans = {}

    def first():
        entered.set()
        start = time.perf_counter()
        eocal.refine(surveys[0], residuals=False)
        spans["first"] = (start, time.perf_counter())

    def second():
        entered.wait()
        time.sleep(0.005)
        start = time.perf_counter()
        eocal.refine(surveys[1], residuals=False)
        spans["second"] = (start, time.perf_counter())

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert spans["second"][0] < spans["first"][1], spans


def test_ctrl_c_after_write_calibration_raises_keyboard_interrupt(tmp_path):
    # The library installs no signal handler: Python's SIGINT stays Python's, during and after
    # eocal's calls (write_calibration writes through the library's atomic outputs).
    script = tmp_path / "interrupt.py"
    script.write_text(
        "import os, signal, sys, threading, time\n"
        "import eocal\n"
        "obs, _, _ = eocal.simulate(num_targets=50, seed=1)\n"
        "r = eocal.refine(obs)\n"
        "eocal.write_calibration(sys.argv[1], r)\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    time.sleep(5)\n"
        "    print('no interrupt')\n"
        "except KeyboardInterrupt:\n"
        "    print('KeyboardInterrupt after')\n"
        "big = eocal.simulate(num_targets=200000, seed=2)[0]\n"
        "threading.Timer(0.05, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
        "try:\n"
        "    eocal.write_calibration(sys.argv[1], eocal.refine(big))\n"
        "    time.sleep(5)\n"
        "    print('no interrupt')\n"
        "except KeyboardInterrupt:\n"
        "    print('KeyboardInterrupt during')\n")
    out = subprocess.run([sys.executable, str(script), str(tmp_path / "cal.json")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[:2] == ["KeyboardInterrupt after", "KeyboardInterrupt during"], \
        out.stdout + out.stderr
    # Nothing was left half-written beside the output.
    assert [p.name for p in tmp_path.iterdir() if ".tmp." in p.name] == []


def test_json_round_trip(tmp_path):
    obs, _, _ = eocal.simulate(num_targets=100, seed=5)
    r = eocal.refine(obs, terms=["RC"])
    path = str(tmp_path / "cal.json")
    eocal.write_calibration(path, r)
    back = eocal.read_calibration(path)
    # R and its Euler angles come back to the last bits (the JSON holds both, in 17 digits).
    np.testing.assert_allclose(back.calibration.R, r.calibration.R, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.calibration.euler_deg, r.calibration.euler_deg, rtol=0,
                               atol=1e-13)
    np.testing.assert_array_equal(back.calibration.T, r.calibration.T)
    assert back.calibration.terms == r.calibration.terms
    assert back.sigma == r.sigma
    np.testing.assert_array_equal(back.covariance, r.covariance)
    np.testing.assert_array_equal(back.residual_az_deg, r.residual_az_deg)
    assert eocal.calibration_from_json(r.to_json()).calibration.pitch_offset_deg == \
        r.calibration.pitch_offset_deg


def test_locate_and_point_are_inverse():
    cal = eocal.Calibration(roll_deg=0.1, pitch_deg=-0.2, yaw_deg=12, tx=0.15, ty=-0.1, tz=0.25,
                            pitch_offset_deg=-0.05, terms={"RC": 0.02})
    rng = np.random.default_rng(1)
    az, el, r = rng.uniform(0, 360, 1000), rng.uniform(-5, 60, 1000), rng.uniform(100, 5000, 1000)
    targets = eocal.locate(cal, az, el, r)
    assert targets.shape == (1000, 3)
    a2, e2, r2 = eocal.point(cal, targets)
    np.testing.assert_allclose((a2 - az + 180) % 360 - 180, 0, atol=1e-9)
    np.testing.assert_allclose(e2, el, atol=1e-9)
    np.testing.assert_allclose(r2, r, atol=1e-8)  # the laser range reading (RC applied)
    # Face 2 (plunged) readings round-trip too.
    a3, e3, r3 = eocal.point(cal, targets, face=2)
    assert (e3 > 90).all()
    np.testing.assert_allclose(eocal.locate(cal, a3, e3, r3), targets, atol=1e-6)
    # Invalid readings and targets are errors naming the element, not NaN or a point behind.
    for bad, match in (((az, el, -r), r"range_m\[0\] = -"), ((az * np.nan, el, r), r"az_deg\[0\]"),
                       ((az, el + 300, r), r"el_deg\[0\]")):
        with pytest.raises(eocal.Error, match=match):
            eocal.locate(cal, *bad)
    with pytest.raises(eocal.Error, match=r"target_in_local\[0, 1\]"):
        eocal.point(cal, np.array([[1.0, np.inf, 1.0]]))


def test_help_is_useful():
    for f in (eocal.refine, eocal.read_observations, eocal.simulate, eocal.locate, eocal.point,
              eocal.closed_form, eocal.paper_flow, eocal.read_calibration, eocal.write_calibration):
        assert f.__doc__ and len(f.__doc__) > 60, f
    assert "sigma_arcsec" in eocal.refine.__doc__ and "terms" in eocal.refine.__doc__


def test_data_snooping_through_python():
    obs, _, _ = eocal.simulate(num_targets=300, max_el_deg=3, outlier_fraction=0.01,
                               outlier_size_deg=0.02, seed=4)
    r = eocal.refine(obs, loss="none", sigma_range_m=0.3, data_snooping=True)
    assert r.rejected.sum() >= 1
    assert np.all(r.outliers[r.rejected])
    tested = ~np.isnan(r.redundancy)
    assert tested.sum() >= 290
    assert np.all((r.redundancy[tested] > 0) & (r.redundancy[tested] <= 1))
    assert np.all(np.abs(r.w[tested & ~r.rejected]) < 4.9)


def test_station_keeps_full_precision(tmp_path):
    # The same WGS84 survey read with the station as text and as numbers with 9 decimals.
    path = tmp_path / "g.csv"
    path.write_text("gimbal_az_deg,gimbal_el_deg,ref_lat_deg,ref_lon_deg,ref_h_m\n"
                    "10,1,34.2100000,108.9000000,460\n120,2,34.1900000,108.9100000,455\n"
                    "250,3,34.2000000,108.8800000,470\n")
    a = eocal.read_observations(str(path), station="34.200000123,108.900000456,450.0000007")
    b = eocal.read_observations(str(path), station=(34.200000123, 108.900000456, 450.0000007))
    np.testing.assert_array_equal(a.target_in_local, b.target_in_local)


def test_autodiff_evaluation_gives_the_batched_estimate():
    obs, _, _ = eocal.simulate(num_targets=200, outlier_fraction=0.05, seed=6)
    batched = eocal.refine(obs, sigma_range_m=0.3)
    autodiff = eocal.refine(obs, sigma_range_m=0.3, evaluation="autodiff")
    assert np.allclose(autodiff.calibration.euler_deg, batched.calibration.euler_deg,
                       rtol=0, atol=1e-9)
    assert np.allclose(autodiff.calibration.T, batched.calibration.T, rtol=0, atol=1e-9)
    assert np.array_equal(autodiff.outliers, batched.outliers)
    with pytest.raises(eocal.Error):
        eocal.refine(obs, evaluation="numeric")
