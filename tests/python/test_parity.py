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
