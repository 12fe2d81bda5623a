#!/usr/bin/env python3
"""Calibrating many surveys on a dask.distributed cluster with the eocal Python module.

Each survey is an independent task: the workers read their observation files and refine them;
only the results (pickled as their calibration JSON) travel back. The same code runs on a laptop
(a LocalCluster, below) or a cluster (Client("tcp://scheduler:8786"), dask-jobqueue on Slurm).
A survey that fails (a malformed file, a fit that cannot run) does not stop the others: its
entry is its eocal.Error message, as `eocal batch` puts it in its row.

  PYTHONPATH=build/python python3 examples/dask_refine.py [--station=LAT,LON,H] runs/*.csv
"""
import sys

import eocal


def refine_file(path, station=None, **refine_keywords):
    """One task: read and refine one survey; `station` (lat, lon, h) for WGS84 references, the
    other keywords are eocal.refine's (the CLI flags). Returns the Result, or the error's text."""
    try:
        return eocal.refine(eocal.read_observations(path, station=station), **refine_keywords)
    except eocal.Error as error:
        return str(error)


def refine_many(client, paths, station=None, **refine_keywords):
    """Maps refine_file over `paths` on the cluster of `client`; returns, in order, a Result or
    the error message of each survey."""
    futures = client.map(refine_file, paths, station=station, **refine_keywords, pure=False)
    return client.gather(futures)


def main(argv):
    from dask.distributed import Client, LocalCluster
    station = None
    paths = []
    for arg in argv:
        if arg.startswith("--station="):
            station = arg[len("--station="):]
        else:
            paths.append(arg)
    # One thread per worker process: each solve is single-threaded, the workers are the
    # parallelism (as `eocal batch --threads`).
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        for path, result in zip(paths, refine_many(client, paths, station=station, sigma_arcsec=5)):
            if isinstance(result, str):
                print("%s: failed: %s" % (path, result.splitlines()[0]))
                continue
            cal = result.calibration
            print("%s: %s, roll %.6f pitch %.6f yaw %.6f deg, sky RMS %.2f arcsec, %d outliers" %
                  (path, "usable" if result.usable else "NOT USABLE", *cal.euler_deg,
                   result.sky_rms_arcsec, result.num_outliers))


if __name__ == "__main__":
    main(sys.argv[1:])
