#!/usr/bin/env python3
"""Calibrating many surveys on a dask.distributed cluster with the eocal Python module.

Each survey is an independent task: the workers read their observation files and refine them;
only the results (pickled as their calibration JSON) travel back. The same code runs on a laptop
(a LocalCluster, below) or a cluster (Client("tcp://scheduler:8786"), dask-jobqueue on Slurm).

  PYTHONPATH=build/python python3 examples/dask_refine.py runs/*.csv
"""
import sys

import eocal


def refine_file(path, **refine_keywords):
    """One task: read and refine one survey; the keywords are eocal.refine's (the CLI flags)."""
    return eocal.refine(eocal.read_observations(path), **refine_keywords)


def refine_many(client, paths, **refine_keywords):
    """Maps refine_file over `paths` on the cluster of `client`; returns the results in order.

    A survey that fails raises its eocal.Error when its result is gathered: with
    errors="skip" semantics wanted, wrap refine_file in a try/except that returns the message.
    """
    futures = client.map(refine_file, paths, **refine_keywords, pure=False)
    return client.gather(futures)


def main(paths):
    from dask.distributed import Client, LocalCluster
    # One thread per worker process: each solve is single-threaded, the workers are the
    # parallelism (as `eocal batch --threads`).
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        for path, result in zip(paths, refine_many(client, paths, sigma_arcsec=5)):
            cal = result.calibration
            print("%s: roll %.6f pitch %.6f yaw %.6f deg, sky RMS %.2f arcsec, %d outliers" %
                  (path, *cal.euler_deg, result.sky_rms_arcsec, result.num_outliers))


if __name__ == "__main__":
    main(sys.argv[1:])
