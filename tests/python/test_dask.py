"""The dask.distributed example (examples/dask_refine.py) on a LocalCluster of two workers."""
import os
import pickle
import sys

import numpy as np
import pytest

import eocal

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples"))


def test_results_and_calibrations_pickle():
    obs, truth, _ = eocal.simulate(num_targets=100, seed=2)
    r = eocal.refine(obs)
    back = pickle.loads(pickle.dumps(r))
    np.testing.assert_allclose(back.calibration.R, r.calibration.R, atol=1e-15)
    assert back.full == r.full and back.sigma == r.sigma
    t = pickle.loads(pickle.dumps(truth))
    np.testing.assert_array_equal(t.R, truth.R)


def test_refine_many_on_a_local_cluster(tmp_path):
    distributed = pytest.importorskip(
        "distributed", reason="python3-distributed is not installed: the dask example is not run")
    import dask_refine
    paths = []
    for seed in range(6):
        obs, truth, _ = eocal.simulate(num_targets=300, outlier_fraction=0.05, seed=seed)
        path = tmp_path / ("s%d.csv" % seed)
        t = obs.target_in_local
        rng = np.linalg.norm(t, axis=1)
        with open(path, "w") as f:
            f.write("gimbal_az_deg,gimbal_el_deg,gimbal_range_m,ref_az_deg,ref_el_deg,ref_range_m\n")
            for i in range(len(obs)):
                f.write("%r,%r,%r,%r,%r,%r\n" % (
                    obs.gimbal_az_deg[i], obs.gimbal_el_deg[i], obs.gimbal_range_m[i],
                    np.degrees(np.arctan2(t[i, 0], t[i, 1])) % 360,
                    np.degrees(np.arcsin(t[i, 2] / rng[i])), rng[i]))
        paths.append(str(path))
    # A broken survey among them: its entry is its error, the others are calibrated.
    (tmp_path / "broken.csv").write_text("gimbal_az_deg,gimbal_el_deg\n1,x\n")
    paths.insert(3, str(tmp_path / "broken.csv"))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        results = dask_refine.refine_many(client, paths, sigma_arcsec=5)
    assert len(results) == 7
    assert isinstance(results[3], str) and "broken.csv:1:1" in results[3]
    del paths[3], results[3]
    for path, r in zip(paths, results):
        local = eocal.refine(eocal.read_observations(path), sigma_arcsec=5)
        np.testing.assert_allclose(r.calibration.R, local.calibration.R, atol=1e-14)
        assert r.num_outliers == local.num_outliers


def test_refine_file_passes_the_station_through(tmp_path):
    # Without a cluster: the task function itself, on a WGS84 survey that needs its station.
    import dask_refine
    eocal_binary = os.environ.get("EOCAL_BINARY")
    if eocal_binary is None:
        pytest.skip("no eocal command: set EOCAL_BINARY")
    import subprocess
    path = str(tmp_path / "w.csv")
    subprocess.run([eocal_binary, "simulate", "--num_targets=80", "--station=34.2,108.9,450",
                    "--output=" + path], check=True, capture_output=True)
    without = dask_refine.refine_file(path)
    assert isinstance(without, str) and "station" in without
    r = dask_refine.refine_file(path, station=(34.2, 108.9, 450), sigma_arcsec=5)
    assert r.usable and r.num_observations == 80
