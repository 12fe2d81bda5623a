"""Python at parity with the CLI: results read from files locate and point, scalars and single
targets, directions, observations that slice, pickle and convert to pandas, real signatures,
the verdict and the units of the keys."""
import inspect
import json
import os
import pickle
import subprocess

import numpy as np
import pytest

import eocal

EOCAL = os.environ.get("EOCAL_BINARY")


def _survey(**kw):
    obs, truth, outlier = eocal.simulate(num_targets=120, seed=7, **kw)
    return obs, truth, outlier


def test_read_calibration_gives_what_locate_and_point_take(tmp_path):
    obs, truth, _ = _survey()
    r = eocal.refine(obs)
    path = str(tmp_path / "cal.json")
    eocal.write_calibration(path, r)
    back = eocal.read_calibration(path)
    # A Result read from a file, numbers: one target, 3 values.
    x = eocal.locate(back, 10.0, 20.0, 500.0)
    assert x.shape == (3,)
    np.testing.assert_allclose(x, eocal.locate(r.calibration, [10.0], [20.0], [500.0])[0])
    az, el, rho = eocal.point(back, x)
    assert isinstance(az, float)
    assert (az, el, rho) == pytest.approx((10.0, 20.0, 500.0), abs=1e-7)
    # Star readings: directions, unit vectors, without a fake range.
    d = eocal.locate(back, [10.0, 200.0], [20.0, 60.0])
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    np.testing.assert_allclose(d[0], x / np.linalg.norm(x - back.calibration.R @ back.calibration.T),
                               atol=1e-3)
    with pytest.raises(eocal.Error, match="eocal.Calibration or an eocal.Result"):
        eocal.locate("cal.json", 1.0, 2.0, 3.0)


def test_verdict_and_units_of_a_result():
    obs, _, _ = eocal.simulate(num_targets=300, min_range_m=100, max_range_m=5000,
                               outlier_fraction=0.1, seed=1)
    good = eocal.refine(obs)
    assert good.usable and good.unusable_reasons == []
    assert good.predicted_pointing_arcsec > 0
    assert good.length_unit == "m"
    paper = eocal.paper_flow(obs)
    assert not paper.usable
    assert any("diverged" in reason for reason in paper.unusable_reasons)
    assert json.loads(paper.to_json())["usable"] is False


def test_observations_slice_pickle_and_columns():
    obs, _, outlier = _survey(outlier_fraction=0.1)
    inliers = obs[~outlier]
    assert len(inliers) == int((~outlier).sum())
    np.testing.assert_array_equal(inliers.gimbal_az_deg, obs.gimbal_az_deg[~outlier])
    assert obs[3:6].id == obs.id[3:6] and obs[[0, 5]].id == [obs.id[0], obs.id[5]]
    assert len(obs[-1]) == 1 and obs[-1].id == [obs.id[-1]]
    with pytest.raises(IndexError):
        obs[np.ones(3, dtype=bool)]
    back = pickle.loads(pickle.dumps(obs))
    for column in ("gimbal_az_deg", "gimbal_el_deg", "gimbal_range_m", "weight", "target_in_local",
                   "face", "reference_is_direction", "masked", "ref_az_deg", "ref_el_deg",
                   "ref_range_m"):
        np.testing.assert_array_equal(getattr(back, column), getattr(obs, column), err_msg=column)
    assert back.id == obs.id and back.azimuth == obs.azimuth
    # The same fit from the copy.
    assert eocal.refine(back).calibration.euler_deg == eocal.refine(obs).calibration.euler_deg


def test_dataframe_round_trip():
    pd = pytest.importorskip("pandas")
    obs, _, _ = _survey()
    df = obs.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == len(obs)
    assert list(df.columns[:3]) == ["id", "gimbal_az_deg", "gimbal_el_deg"]
    again = eocal.Observations.from_dataframe(df)
    np.testing.assert_allclose(again.target_in_local, obs.target_in_local, rtol=1e-12, atol=1e-9)
    assert again.id == obs.id
    with pytest.raises(eocal.Error, match="gimbal_el_deg"):
        eocal.Observations.from_dataframe(df.drop(columns=["gimbal_el_deg"]))


def test_real_signatures_from_the_option_table():
    sig = inspect.signature(eocal.refine)
    names = [o["name"] for o in eocal.options() if o["name"] != "method"]
    assert list(sig.parameters)[1:] == names
    assert sig.parameters["loss"].default == "cauchy"
    assert sig.parameters["threads"].default == 1
    assert sig.parameters["sigma_arcsec"].kind == inspect.Parameter.KEYWORD_ONLY
    assert "method" in inspect.signature(eocal.calibrate).parameters
    with pytest.raises(eocal.Error, match="bogus"):
        eocal.refine(_survey()[0], bogus=1)


def test_array_errors_name_the_one_based_row():
    with pytest.raises(eocal.Error) as e:
        eocal.Observations([1.0, 2.0, 3.0], [1.0, 2.0, np.nan], ref_az_deg=[1, 2, 3],
                           ref_el_deg=[1, 2, 3], ref_range_m=[5, 5, 5])
    assert e.value.line == 3 and "row 3" in str(e.value)


def test_tpoint_term_list_write_read_and_terms(tmp_path):
    mmt = os.path.join(os.path.dirname(__file__), "..", "data", "mmt", "k_and_e.dat")
    obs = eocal.read_observations(mmt, tpoint_south_zero=True)
    r = eocal.refine(obs, terms=["CA", "NPAE", "TF", "TX"], loss="none")
    path = str(tmp_path / "m.mod")
    eocal.write_tpoint(path, r, south_zero=True, caption="MMT k_and_e")
    back = eocal.read_tpoint(path)
    assert back["south_zero"] and back["caption"] == "MMT k_and_e"
    assert back["num_observations"] == len(obs)
    terms = eocal.tpoint_terms(r, south_zero=True)
    assert list(back["terms"]) == list(terms) == ["IA", "IE", "AN", "AW", "CA", "NPAE", "TF", "TX"]
    for name, (value, sigma) in terms.items():
        assert back["terms"][name][0] == pytest.approx(value, abs=1e-4)
        assert back["terms"][name][1] == pytest.approx(sigma, abs=1e-5)
    # S=0 flips CA's sign against the fit's north_cw value.
    assert terms["CA"][0] == pytest.approx(-r.calibration.terms["CA"], abs=1e-4)
    with pytest.raises(eocal.Error, match="S=0"):
        eocal.read_calibration(path)
    north = str(tmp_path / "n.mod")
    eocal.write_tpoint(north, r)
    assert eocal.read_calibration(north).calibration.terms["CA"] == pytest.approx(
        r.calibration.terms["CA"], abs=1e-4)


def test_plan_from_python_selects_and_predicts(tmp_path):
    az = np.radians(np.arange(0, 360, 30.0))
    rings = [np.c_[r * np.cos(e) * np.sin(az), r * np.cos(e) * np.cos(az), r * np.sin(e) + 0 * az]
             for e in np.radians([2.0, 20.0, 45.0]) for r in (300.0, 3000.0)]
    candidates = np.vstack(rings)
    all_of = eocal.plan(candidates, sigma_range_m=0.3)
    best = eocal.plan(candidates, select=12, sigma_range_m=0.3, report=str(tmp_path / "p.html"))
    assert len(best["selected"]) == 12 and len(set(best["selected"])) == 12
    assert best["determined"] and best["sigma"]["roll_deg"] > 0
    # Twelve well-chosen targets are worse than all 72, but within a small factor.
    assert all_of["worst_pointing_arcsec"] < best["worst_pointing_arcsec"]
    assert best["worst_pointing_arcsec"] < 3 * all_of["worst_pointing_arcsec"]
    assert best["map"].shape[1] == 5
    assert (tmp_path / "p.html").read_text().startswith("<!DOCTYPE html>")


def test_batch_and_drift_from_python(tmp_path):
    paths = []
    for k in range(3):
        obs, _, _ = eocal.simulate(num_targets=60, seed=20 + k)
        path = tmp_path / ("s%d.csv" % k)
        # Through the CLI's simulate would do as well; here the library writes the CSV.
        paths.append(str(path))
        df_rows = ["id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,ref_az_deg,ref_el_deg,ref_range_m"]
        for i in range(len(obs)):
            df_rows.append("%s,%.12f,%.12f,%.12f,%.12f,%.12f,%.12f" % (
                obs.id[i], obs.gimbal_az_deg[i], obs.gimbal_el_deg[i], obs.gimbal_range_m[i],
                obs.ref_az_deg[i], obs.ref_el_deg[i], obs.ref_range_m[i]))
        path.write_text("\n".join(df_rows) + "\n")
    (tmp_path / "broken.csv").write_text("id,gimbal_az_deg\nA,x\n")
    out = tmp_path / "out" / "deeper"
    s = eocal.batch(paths + [str(tmp_path / "broken.csv")], str(out), loss="huber")
    assert s.num_calibrated == 3 and s.num_failed == 1
    failed = [r for r in s.rows if r["status"] == "failed"]
    assert failed[0]["name"] == "broken" and "broken.csv:1:1" in failed[0]["error"]
    assert (out / "s0.json").exists()
    assert json.loads((out / "s0.json").read_text())["options"]["loss"] == "huber"
    assert s.csv().splitlines()[0].startswith("name,label,status")
    again = eocal.batch(paths, str(out), loss="huber")
    assert again.num_up_to_date == 3
    drift = s.drift()
    assert drift["failed"] == ["broken"] and drift["flags"] == []  # no labels: no series
    assert "Failed surveys (1, left out)" in s.drift_report()


def test_length_unit_names_lengths(tmp_path):
    obs, _, _ = _survey()
    path = str(tmp_path / "cal.json")
    feet = eocal.read_observations(os.path.join(os.path.dirname(__file__), "..", "data",
                                                "paper_example.csv"), azimuth="x_ccw",
                                   length_unit="ft")
    assert feet.length_unit == "ft"
    r = eocal.paper_flow(feet)
    assert r.length_unit == "ft"
    eocal.write_calibration(path, r)
    assert json.loads(open(path).read())["length_unit"] == "ft"
    with pytest.raises(eocal.Error, match="length unit"):
        eocal.read_observations(os.path.join(os.path.dirname(__file__), "..", "data",
                                             "paper_example.csv"), length_unit="metres 2")


def test_harmonic_terms_through_python_match_the_cli(tmp_path):
    """TPOINT's harmonic and Nasmyth terms: fitted from Python as from the CLI, term lists with
    them read back, and every published .mod of ../shared/realdata read."""
    stars = str(tmp_path / "stars.csv")
    subprocess.run([EOCAL, "simulate", "--directions", "--num_targets=120", "--min_el_deg=15",
                    "--max_el_deg=85", "--angle_noise_arcsec=1", "--tx=0", "--ty=0", "--tz=0",
                    "--term_truth=HASA2:2,HECE3:-15,NRX:4", "--output=" + stars],
                   check=True, capture_output=True)
    cli_json = str(tmp_path / "cli.json")
    subprocess.run([EOCAL, "calibrate", "--observations=" + stars, "--terms=HASA2,HECE3,NRX",
                    "--loss=none", "--output=" + cli_json], check=True, capture_output=True)
    cli = json.loads(open(cli_json).read())
    r = eocal.refine(eocal.read_observations(stars), terms=["HASA2", "HECE3", "NRX"], loss="none")
    for name in ("HASA2", "HECE3", "NRX"):
        assert r.calibration.terms[name] == pytest.approx(cli["terms"][name]["value_arcsec"],
                                                          abs=1e-6)
        assert r.calibration.terms[name] == pytest.approx(
            {"HASA2": 2, "HECE3": -15, "NRX": 4}[name], abs=5 * r.sigma[name + "_arcsec"])
    assert pickle.loads(pickle.dumps(r.calibration)).terms == r.calibration.terms
    mod = str(tmp_path / "h.mod")
    eocal.write_tpoint(mod, r)
    back = eocal.read_calibration(mod)
    for name in ("HASA2", "HECE3", "NRX"):
        assert back.calibration.terms[name] == pytest.approx(r.calibration.terms[name], abs=1e-4)
    # A batch summary has a harmonic's columns (value and sigma) when a survey fitted it.
    out = tmp_path / "batch"
    subprocess.run([EOCAL, "batch", "--output_dir=" + str(out), "--terms=HASA2,NRX", "--loss=none",
                    stars], check=True, capture_output=True)
    header = (out / "summary.csv").read_text().splitlines()[0].split(",")
    assert {"HASA2_arcsec", "sigma_HASA2_arcsec", "NRX_arcsec"} <= set(header)
    realdata = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "realdata")
    mods = [os.path.join(d, f) for d, _, fs in os.walk(realdata) for f in fs if f.endswith(".mod")]
    if not mods:
        pytest.skip("../shared/realdata is not present")
    for path in mods:
        listed = eocal.read_tpoint(path)
        cal = eocal.read_calibration(path).calibration
        for name in listed["terms"]:
            if name not in ("IA", "IE", "AN", "AW"):
                assert name.replace("TX10", "TX") in cal.terms or listed["terms"][name][0] == 0
    # Python's automatic selection over the whole vocabulary is the CLI's (AuxTel 2022).
    run = os.path.join(realdata, "lsst_auxtel_20220406", "AT_point_data_20220406_tw004_corr.dat")
    auto = eocal.refine(eocal.read_observations(run, exclude=["39"]), terms="auto", loss="none")
    cli_auto = str(tmp_path / "auto.json")
    subprocess.run([EOCAL, "calibrate", "--observations=" + run, "--exclude=39", "--terms=auto",
                    "--loss=none", "--output=" + cli_auto], check=True, capture_output=True)
    selected = json.loads(open(cli_auto).read())["term_selection"]["selected"]
    assert " ".join(auto.term_selection["selected"]) == selected
    assert auto.sky_rms_arcsec <= 1.45


def test_reference_sigmas_through_python_match_the_cli(tmp_path):
    """ref_sigma_m: simulate declares it, Observations take it, slices, pickles and DataFrames
    keep it, and refine() gives what `eocal calibrate` gives on the same file."""
    obs, _, _ = eocal.simulate(num_targets=80, min_range_m=100, max_range_m=1500,
                               angle_noise_arcsec=2, range_noise_m=0.005, target_sigma_m=0.02,
                               seed=9)
    np.testing.assert_array_equal(obs.ref_sigma_m, np.full(80, 0.02))
    np.testing.assert_array_equal(obs[5:9].ref_sigma_m, np.full(4, 0.02))
    back = pickle.loads(pickle.dumps(obs))
    np.testing.assert_array_equal(back.ref_sigma_m, obs.ref_sigma_m)
    made = eocal.Observations(obs.gimbal_az_deg, obs.gimbal_el_deg,
                              gimbal_range_m=obs.gimbal_range_m, ref_az_deg=obs.ref_az_deg,
                              ref_el_deg=obs.ref_el_deg, ref_range_m=obs.ref_range_m,
                              ref_sigma_m=obs.ref_sigma_m)
    kw = dict(loss="none", sigma_arcsec=2, sigma_range_m=0.005)
    declared = eocal.refine(made, **kw)
    exact = eocal.refine(eocal.Observations(obs.gimbal_az_deg, obs.gimbal_el_deg,
                                            gimbal_range_m=obs.gimbal_range_m,
                                            ref_az_deg=obs.ref_az_deg, ref_el_deg=obs.ref_el_deg,
                                            ref_range_m=obs.ref_range_m), **kw)
    assert declared.calibration.euler_deg != exact.calibration.euler_deg
    # The CLI on the CSV of the same survey.
    pd = pytest.importorskip("pandas")
    df = obs.to_dataframe()
    assert "ref_sigma_m" in df.columns
    np.testing.assert_array_equal(eocal.Observations.from_dataframe(df).ref_sigma_m, obs.ref_sigma_m)
    csv = tmp_path / "s.csv"
    df.to_csv(csv, index=False, float_format="%.17g")
    out = tmp_path / "c.json"
    subprocess.run([os.environ.get("EOCAL_BINARY", "eocal"), "calibrate", f"--observations={csv}",
                    "--loss=none", "--sigma_arcsec=2", "--sigma_range_m=0.005", f"--output={out}"],
                   check=True, capture_output=True)
    cli = json.loads(out.read_text())
    for k, name in enumerate(("roll", "pitch", "yaw")):
        assert cli["euler_xyz_deg"][name] == pytest.approx(declared.calibration.euler_deg[k],
                                                           abs=1e-9)
    assert cli["refinement"]["global_test"]["accepted"]
    with pytest.raises(eocal.Error, match="target_sigma_m"):
        eocal.simulate(gps_noise_m=0.01, target_sigma_m=0.02)
    with pytest.raises(eocal.Error, match="needs reference positions"):
        eocal.simulate(target_sigma_m=0.02, directions=True)


def test_adjust_and_intersect_match_the_cli(tmp_path):
    """eocal.adjust() and eocal.intersect() give what `eocal adjust` and `eocal apply --network`
    give on the same files."""
    site = tmp_path / "site"
    run = lambda *args: subprocess.run([os.environ.get("EOCAL_BINARY", "eocal"), *args],
                                       check=True, capture_output=True, text=True)
    run("simulate", "--num_trackers=3", "--num_targets=30", "--target_sigma_m=0.02",
        "--angle_noise_arcsec=2", "--range_noise_m=0.005", "--gimbal_ranges=false",
        f"--output_dir={site}")
    files = [str(site / n) for n in ("observations.csv", "targets.csv", "trackers.csv")]
    out = tmp_path / "out"
    run("adjust", f"--observations={files[0]}", f"--targets={files[1]}",
        f"--trackers={files[2]}", "--loss=none", f"--output_dir={out}")
    r = eocal.adjust(*files, loss="none")
    assert r["converged"] and set(r["trackers"]) == {"T1", "T2", "T3"}
    cli = json.loads((out / "T2.json").read_text())
    assert cli["euler_xyz_deg"]["yaw"] == pytest.approx(
        r["trackers"]["T2"].calibration.euler_deg[2], abs=1e-9)
    assert r["tracker_covariance"].shape == (21, 21)
    targets = r["targets"]
    assert targets["position"].shape == (30, 3) and targets["covariance"].shape == (30, 3, 3)
    assert targets["known"].sum() == 10 and np.isnan(targets["shift"][~targets["known"]]).all()
    # The readings' residuals: those of readings.csv, in the observations' order.
    cli_rows = [l.split(",") for l in (out / "readings.csv").read_text().splitlines()[1:]]
    np.testing.assert_allclose(r["readings"]["az_residual_arcsec"],
                               [float(l[2]) for l in cli_rows], atol=1e-4)
    assert np.isnan(r["readings"]["range_residual_m"]).all()  # angles only
    # One unknown target's readings by T1 and T3 (angles only), through both.
    lines = [l.split(",") for l in open(files[0]).read().splitlines()[1:]]
    seen = [l for l in lines if l[1] == "U20" and l[0] in ("T1", "T3")]
    readings = tmp_path / "readings.csv"
    readings.write_text("tracker,id,gimbal_az_deg,gimbal_el_deg\n" +
                        "".join(f"{l[0]},{l[1]},{l[2]},{l[3]}\n" for l in seen))
    located = run("apply", f"--network={out / 'network.json'}", f"--input={readings}").stdout
    row = located.splitlines()[1].split(",")
    for network in (r["network"], str(out / "network.json")):
        position, covariance = eocal.intersect(network, [l[0] for l in seen],
                                               [float(l[2]) for l in seen],
                                               [float(l[3]) for l in seen])
        np.testing.assert_allclose(position, [float(v) for v in row[1:4]], atol=2e-6)
        np.testing.assert_allclose(np.sqrt(np.diag(covariance)), [float(v) for v in row[4:7]],
                                   rtol=1e-4)
    with pytest.raises(eocal.Error, match="one tracker without a laser range"):
        eocal.intersect(r["network"], ["T1"], [10.0], [5.0])


def test_adjust_outlier_verdict_matches_the_cli(tmp_path):
    """A blunder in a site's readings: eocal.adjust() and `eocal adjust` (robust, refit) give one
    verdict, the same w-tests and redundancy numbers, and refit=... is refused with loss='none'."""
    site = tmp_path / "site"
    binary = os.environ.get("EOCAL_BINARY", "eocal")
    run = lambda *args: subprocess.run([binary, *args], check=True, capture_output=True,
                                       text=True)
    run("simulate", "--num_trackers=3", "--num_targets=24", f"--output_dir={site}", "--seed=3")
    lines = (site / "observations.csv").read_text().splitlines()
    row = lines[7].split(",")
    row[2] = repr(float(row[2]) + 0.02)  # 72 arcsec on an azimuth
    lines[7] = ",".join(row)
    (site / "observations.csv").write_text("\n".join(lines) + "\n")
    files = [str(site / n) for n in ("observations.csv", "targets.csv", "trackers.csv")]
    out = tmp_path / "out"
    run("adjust", f"--observations={files[0]}", f"--targets={files[1]}",
        f"--trackers={files[2]}", f"--output_dir={out}")
    r = eocal.adjust(*files)
    readings = r["readings"]
    assert r["num_outliers"] == 1 and readings["outlier"][6] and not readings["in_fit"][6]
    assert np.isnan(readings["w"][6])
    header, *rows = [l.split(",") for l in (out / "readings.csv").read_text().splitlines()]
    column = {name: k for k, name in enumerate(header)}
    assert [int(l[column["outlier"]]) for l in rows] == list(readings["outlier"].astype(int))
    cli_w = np.array([float(l[column["w"]]) if l[column["w"]] else np.nan for l in rows])
    np.testing.assert_allclose(readings["w"], cli_w, atol=1e-4, equal_nan=True)
    network = json.loads((out / "network.json").read_text())
    assert network["num_outliers"] == r["num_outliers"]
    assert network["w_test"]["critical_value"] == pytest.approx(r["w_test_critical_value"])
    report = tmp_path / "site.html"
    eocal.adjust(*files, report=str(report))
    cli_report = tmp_path / "cli.html"
    run("adjust", f"--observations={files[0]}", f"--targets={files[1]}",
        f"--trackers={files[2]}", f"--output_dir={tmp_path / 'again'}", f"--report={cli_report}")
    assert report.read_text() == cli_report.read_text()  # one report, both ways
    assert report.read_text().count("<ellipse") == 24
    with pytest.raises(eocal.Error, match="names the same file as targets"):
        eocal.adjust(*files, report=files[1])
    assert (site / "targets.csv").read_text().startswith("id,")
    with pytest.raises(eocal.Error, match="refit takes no effect"):
        eocal.adjust(*files, loss="none", refit=True)
    with pytest.raises(eocal.Error, match="w_test_alpha"):
        eocal.adjust(*files, w_test_alpha=1.5)


def test_adjust_takes_dataframes_as_its_files(tmp_path):
    """eocal.adjust() on DataFrames of the three files gives what it gives on the files; a bad
    cell is named by its line in the DataFrame's CSV."""
    pd = pytest.importorskip("pandas")
    site = tmp_path / "site"
    subprocess.run([os.environ.get("EOCAL_BINARY", "eocal"), "simulate", "--num_trackers=3",
                    "--num_targets=24", f"--output_dir={site}"], check=True, capture_output=True)
    files = [site / n for n in ("observations.csv", "targets.csv", "trackers.csv")]
    frames = [pd.read_csv(f) for f in files]
    from_files = eocal.adjust(*files, loss="none")  # os.PathLike
    from_frames = eocal.adjust(*frames, loss="none")
    np.testing.assert_allclose(from_frames["targets"]["position"],
                               from_files["targets"]["position"], atol=1e-6)
    assert (from_frames["targets"]["known"] == from_files["targets"]["known"]).all()
    np.testing.assert_allclose(from_frames["tracker_covariance"],
                               from_files["tracker_covariance"], rtol=1e-6)
    bad = frames[0].copy()
    bad.loc[2, "gimbal_el_deg"] = 95.0
    with pytest.raises(eocal.Error, match=r"observations \(DataFrame\):4:"):
        eocal.adjust(bad, frames[1], frames[2])


def test_a_left_nasmyth_run_stays_one_through_slices_and_pickles(tmp_path):
    """A TPOINT run of a left Nasmyth focus (': ROTNL'): its slices and pickles keep the flag, so
    that a fit of NRX or NRY on them is refused as on the whole run."""
    run = tmp_path / "left.dat"
    run.write_text("Cap\n: ALTAZ\n: ROTNL\n-30 14 40.3\n"
                   "010.58 37.42 010.54 37.48 0.4\n015.16 47.40 015.14 47.46 0.2\n"
                   "022.40 63.45 022.42 63.51 0.3\n033.28 42.80 033.25 42.86 0.1\n"
                   "045.23 57.28 045.23 57.33 0.2\n068.04 67.87 068.07 67.92 0.2\n"
                   "110.0 30.0 110.0 30.05 0.1\n200.0 50.0 200.0 50.05 0.1\nEND\n")
    obs = eocal.read_observations(str(run))
    for part in (obs, obs[:7], obs[np.arange(8) != 3], pickle.loads(pickle.dumps(obs))):
        with pytest.raises(eocal.Error, match="right Nasmyth focus"):
            eocal.calibrate(part, terms="NRY")


def test_simulate_site_writes_the_clis_files(tmp_path):
    """eocal.simulate_site() writes the bytes `eocal simulate --num_trackers` writes, with the
    same defaults, and its truth is that of truth.json."""
    binary = os.environ.get("EOCAL_BINARY", "eocal")
    args = dict(num_trackers=2, num_targets=20, outlier_fraction=0.1, target_sigma_m=0.02, seed=9)
    site = eocal.simulate_site(str(tmp_path / "py"), **args)
    subprocess.run([binary, "simulate", f"--output_dir={tmp_path / 'cli'}"] +
                   [f"--{k}={v}" for k, v in args.items()], check=True, capture_output=True)
    for name in ("observations.csv", "targets.csv", "trackers.csv", "truth.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    truth = json.loads((tmp_path / "cli" / "truth.json").read_text())
    assert site["outlier_lines"] == truth["outlier_lines"] and site["outlier_lines"]
    assert site["truth"]["T2"].euler_deg[2] == pytest.approx(
        truth["trackers"][1]["calibration"]["euler_xyz_deg"]["yaw"], abs=1e-9)
    assert site["target_position"].shape == (20, 3)
    files = site["files"]
    r = eocal.adjust(files["observations.csv"], files["targets.csv"], files["trackers.csv"])
    assert r["num_outliers"] >= 1
    with pytest.raises(eocal.Error, match="invalid site options"):
        eocal.simulate_site(str(tmp_path / "x"), known_fraction=2)


def test_calibrate_targets_matches_the_cli(tmp_path):
    """eocal.calibrate_targets() gives what `eocal calibrate --targets` gives on the same files
    (the calibration JSON, the adjusted targets), on DataFrames too; a keyword that takes no
    effect with a targets file is an error, as the flag is."""
    binary = os.environ.get("EOCAL_BINARY", "eocal")
    site = eocal.simulate_site(str(tmp_path / "s"), num_trackers=1, num_targets=30,
                               known_fraction=1.0, target_sigma_m=0.02, sightings=3, seed=4)
    readings, targets = site["files"]["observations.csv"], site["files"]["targets.csv"]
    cal, adjusted = tmp_path / "cal.json", tmp_path / "adjusted.csv"
    subprocess.run([binary, "calibrate", f"--observations={readings}", f"--targets={targets}",
                    f"--output={cal}", f"--targets_output={adjusted}"], check=True,
                   capture_output=True)
    r = eocal.calibrate_targets(readings, targets)
    result = r["result"]
    cli = json.loads(cal.read_text())
    assert result.method == cli["method"] == "network"
    assert result.calibration.euler_deg[2] == pytest.approx(cli["euler_xyz_deg"]["yaw"],
                                                            abs=1e-9)
    assert result.sigma["tx_m"] == pytest.approx(cli["sigma"]["tx"], rel=1e-9)
    assert len(result.residual_az_deg) == 90
    header, *rows = [l.split(",") for l in adjusted.read_text().splitlines()]
    column = {name: k for k, name in enumerate(header)}
    np.testing.assert_allclose(r["targets"]["position"][:, 2],
                               [float(l[column["u_m"]]) for l in rows], atol=1e-6)
    assert r["num_mis_surveyed"] == 0
    with pytest.raises(eocal.Error, match="terms has no effect with targets"):
        eocal.calibrate_targets(readings, targets, terms="auto")
    with pytest.raises(eocal.Error, match="first-order term ACEC"):
        eocal.calibrate_targets(readings, targets, terms="CA,ACEC")
    with pytest.raises(eocal.Error, match="method has no effect with targets"):
        eocal.calibrate_targets(readings, targets, method="svd")
    pd = pytest.importorskip("pandas")
    frames = eocal.calibrate_targets(pd.read_csv(readings), pd.read_csv(targets))
    assert frames["result"].calibration.euler_deg[2] == pytest.approx(
        result.calibration.euler_deg[2], abs=1e-9)


def test_a_networks_terms_match_the_cli(tmp_path):
    """A site whose trackers have axis and range terms: simulate_site()'s term keywords write the
    bytes the flags write (trackers.csv lists the terms), and adjust() fits them as `eocal adjust`
    does (values, sigmas, the joint covariance's size); calibrate_targets(terms=) as calibrate
    --targets --terms."""
    binary = os.environ.get("EOCAL_BINARY", "eocal")
    args = dict(num_trackers=2, num_targets=40, max_el_deg=50, angle_noise_arcsec=2,
                range_noise_m=0.005, ca_arcsec=25, npae_arcsec=-18, rc_m=0.03, seed=6)
    site = eocal.simulate_site(str(tmp_path / "py"), **args)
    subprocess.run([binary, "simulate", f"--output_dir={tmp_path / 'cli'}"] +
                   [f"--{k}={v}" for k, v in args.items()], check=True, capture_output=True)
    for name in ("observations.csv", "targets.csv", "trackers.csv", "truth.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert (tmp_path / "py" / "trackers.csv").read_text().splitlines()[1].endswith(",CA NPAE RC")
    assert site["truth"]["T1"].terms["CA"] == pytest.approx(25.0)
    files = [site["files"][n] for n in ("observations.csv", "targets.csv", "trackers.csv")]
    out = tmp_path / "out"
    subprocess.run([binary, "adjust", f"--observations={files[0]}", f"--targets={files[1]}",
                    f"--trackers={files[2]}", f"--output_dir={out}"], check=True,
                   capture_output=True)
    r = eocal.adjust(*files)
    assert r["tracker_covariance"].shape == (20, 20)
    names = r["tracker_covariance_names"]
    assert names[7:10] == ["T1.CA", "T1.NPAE", "T1.RC"] and names[10] == "T2.roll"
    assert json.loads((out / "network.json").read_text())["tracker_covariance_names"] == names
    assert eocal.read_network(str(out / "network.json")).tracker_covariance_names == names
    assert r["network"].tracker_covariance.shape == (20, 20)
    t1 = r["trackers"]["T1"]
    cli = json.loads((out / "T1.json").read_text())
    assert t1.parameter_names[7:] == ["CA", "NPAE", "RC"]
    for name, key in (("CA", "value_arcsec"), ("NPAE", "value_arcsec"), ("RC", "value_m")):
        assert t1.calibration.terms[name] == pytest.approx(cli["terms"][name][key], abs=1e-9)
    k = t1.parameter_names.index("RC")
    assert np.sqrt(t1.covariance[k, k]) == pytest.approx(cli["terms"]["RC"]["sigma_m"], rel=1e-9)
    one = eocal.simulate_site(str(tmp_path / "one"), num_trackers=1, num_targets=30,
                              known_fraction=1.0, target_sigma_m=0.02, sightings=3,
                              max_el_deg=50, ca_arcsec=25, rc_m=0.03, seed=2)
    readings, targets = one["files"]["observations.csv"], one["files"]["targets.csv"]
    cal = tmp_path / "cal.json"
    subprocess.run([binary, "calibrate", f"--observations={readings}", f"--targets={targets}",
                    "--terms=CA,RC", f"--output={cal}"], check=True, capture_output=True)
    result = eocal.calibrate_targets(readings, targets, terms="CA,RC")["result"]
    assert result.calibration.terms["CA"] == pytest.approx(
        json.loads(cal.read_text())["terms"]["CA"]["value_arcsec"], abs=1e-9)


def test_separate_horizontal_and_vertical_sigmas_round_trip():
    """ref_sigma_h_m and ref_sigma_v_m: taken, kept by slices, pickles and DataFrames, and they
    change the fit against the isotropic sigma."""
    obs, _, _ = eocal.simulate(num_targets=60, min_range_m=50, max_range_m=800,
                               angle_noise_arcsec=2, range_noise_m=0.005, max_el_deg=60, seed=4)
    kw = dict(gimbal_range_m=obs.gimbal_range_m, ref_az_deg=obs.ref_az_deg,
              ref_el_deg=obs.ref_el_deg, ref_range_m=obs.ref_range_m)
    hv = eocal.Observations(obs.gimbal_az_deg, obs.gimbal_el_deg, ref_sigma_h_m=np.full(60, 0.01),
                            ref_sigma_v_m=np.full(60, 0.04), **kw)
    np.testing.assert_array_equal(hv.ref_sigma_v_m, np.full(60, 0.04))
    np.testing.assert_array_equal(hv[2:5].ref_sigma_v_m, np.full(3, 0.04))
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(hv)).ref_sigma_v_m, hv.ref_sigma_v_m)
    pd = pytest.importorskip("pandas")
    df = hv.to_dataframe()
    assert "ref_sigma_h_m" in df.columns and "ref_sigma_m" not in df.columns
    np.testing.assert_array_equal(eocal.Observations.from_dataframe(df).ref_sigma_v_m,
                                  hv.ref_sigma_v_m)
    iso = eocal.Observations(obs.gimbal_az_deg, obs.gimbal_el_deg, ref_sigma_m=np.full(60, 0.01),
                             **kw)
    fit = dict(loss="none", sigma_arcsec=2, sigma_range_m=0.005)
    assert (eocal.refine(hv, **fit).calibration.euler_deg !=
            eocal.refine(iso, **fit).calibration.euler_deg)
    with pytest.raises(eocal.Error, match="go together"):
        eocal.Observations(obs.gimbal_az_deg, obs.gimbal_el_deg, ref_sigma_h_m=np.full(60, 0.01),
                           **kw)
