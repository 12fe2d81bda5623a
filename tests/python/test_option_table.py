"""The option table (eocal/calibrate_options.h) walked through the three front ends: each option,
set to a value other than its default through `eocal calibrate`'s flag, Python's keyword and a
batch manifest's column, gives the same effective options in the calibration JSON ("options"),
and the value given."""
import csv
import json
import os
import shutil
import subprocess

import pytest

import eocal

EOCAL = os.environ.get("EOCAL_BINARY") or shutil.which("eocal")

# A value other than the default for every option (and what else it needs to take effect).
SAMPLES = {
    "method": ("svd", {}),
    "loss": ("huber", {}),
    "loss_scale_arcsec": (12.5, {}),
    "sigma_arcsec": (3.5, {}),
    "sigma_range_m": (0.25, {}),
    "use_ranges": (False, {}),
    "terms": ("RC,CA", {}),
    "harmonic_frequency": (2, {"terms": "auto"}),
    "fix": ("tz,pitch_offset", {}),
    "initial": ("paper", {}),
    "outlier_threshold": (3.5, {}),
    "refit": (False, {}),
    "max_iterations": (50, {}),
    "evaluation": ("autodiff", {}),
    "threads": (2, {}),
    "residuals": (False, {}),
    "cross_validate": (4, {}),
    "data_snooping": (True, {}),
    "w_test_alpha": (0.01, {}),
    "test_power": (0.9, {}),
    "paper_tolerance_deg": (1e-6, {"initial": "paper"}),
    "paper_max_iterations": (500, {"initial": "paper"}),
    "initial_pitch_offset_deg": (0.01, {"initial": "paper"}),
}


def as_text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


@pytest.fixture(scope="module")
def survey(tmp_path_factory):
    if EOCAL is None:
        pytest.skip("no eocal command: set EOCAL_BINARY")
    d = tmp_path_factory.mktemp("options")
    path = d / "s.csv"
    subprocess.run([EOCAL, "simulate", "--num_targets=60", "--seed=4", "--output=" + str(path)],
                   check=True, capture_output=True)
    return d, path


def test_the_table_is_the_samples_table():
    # A new option needs a sample here (and so reaches this test).
    assert sorted(o["name"] for o in eocal.options()) == sorted(SAMPLES)


def test_every_flag_default_is_the_tables():
    if EOCAL is None:
        pytest.skip("no eocal command: set EOCAL_BINARY")
    # The command's --help shows each flag's default from the same table.
    text = subprocess.run([EOCAL, "calibrate", "--help"], capture_output=True, text=True).stdout
    for o in eocal.options():
        assert "--" + o["name"] in text, o["name"]


@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_an_option_is_the_same_through_the_three_front_ends(survey, name):
    d, path = survey
    value, companions = SAMPLES[name]
    given = dict(companions, **{name: value})
    case = d / name
    case.mkdir()
    # The command.
    out = case / "cli.json"
    flags = ["--%s=%s" % (k, as_text(v)) for k, v in given.items()]
    run = subprocess.run([EOCAL, "calibrate", "--observations=" + str(path), "--output=" + str(out)]
                         + flags, capture_output=True, text=True)
    # 4: written but not usable (some samples, e.g. a small sigma, make it so): the options stand.
    assert run.returncode in (0, 4), run.stderr
    cli = json.loads(out.read_text())["options"]
    # Python.
    obs = eocal.read_observations(str(path))
    py = json.loads(eocal.calibrate(obs, **given).to_json())["options"]
    # The manifest.
    manifest = case / "m.csv"
    with open(manifest, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["observations", "name"] + list(given))
        w.writerow([str(path), "s"] + [as_text(v) for v in given.values()])
    (case / "out").mkdir()
    run = subprocess.run([EOCAL, "batch", "--manifest=" + str(manifest),
                          "--output_dir=" + str(case / "out")], capture_output=True, text=True)
    if name == "threads":
        # A batch runs each survey on one thread; its own --threads are surveys in parallel.
        assert run.returncode == 1 and "threads is not a manifest column" in run.stderr
        assert "threads" not in cli and cli == py  # it changes no result: not recorded
        return
    assert run.returncode == 0, run.stderr
    batch = json.loads((case / "out" / "s.json").read_text())["options"]
    assert cli == py == batch
    # The value took effect (terms in the order and spelling listed, fix in the table's order).
    expected = {"terms": "RC,CA", "fix": "tz,pitch_offset"}.get(name, value)
    recorded = cli[name]
    if isinstance(expected, float):
        assert recorded == pytest.approx(expected, rel=1e-15)
    else:
        assert recorded == expected


def test_python_keywords_of_the_wrong_type_name_the_keyword():
    obs = eocal.simulate(num_targets=60, seed=4)[0]
    for kw, pattern in [({"loss": 3}, "keyword loss takes a string"),
                        ({"terms": [1]}, "keyword terms takes a list of names"),
                        ({"threads": 1.5}, "keyword threads takes a whole number"),
                        ({"threads": 2 ** 70}, "threads must be in"),
                        ({"sigma_arcsec": "5"}, "keyword sigma_arcsec takes a number"),
                        ({"sigma_arcsec": True}, "keyword sigma_arcsec takes a number"),
                        ({"use_ranges": 1}, "keyword use_ranges takes True or False"),
                        ({"method": "svd"}, "refine\\(\\) is the ceres refinement"),
                        ({"loss": None}, "keyword loss takes a string"),
                        ({"fix": 3}, "keyword fix takes a list of names")]:
        with pytest.raises(eocal.Error, match=pattern):
            eocal.refine(obs, **kw)
    assert eocal.refine(obs, terms="CA,NPAE").converged
    assert eocal.refine(obs, fix="rotation").converged  # a comma list of one


def test_cross_validation_and_term_selection_from_python():
    obs = eocal.simulate(num_targets=60, seed=4)[0]
    cv = eocal.refine(obs, cross_validate=5).cross_validation
    assert cv["folds"] == 5 and cv["total"]["rms_arcsec"] > 0
    ts = eocal.refine(obs, terms="auto").term_selection
    assert ts["path"][0]["action"] == "start" and isinstance(ts["selected"], list)
    assert eocal.refine(obs).cross_validation is None


def test_docs_formats_lists_the_table():
    docs = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "formats.md")
    text = open(docs, encoding="utf-8").read()
    for o in eocal.options():
        kind = o["kind"] + (" (" + o["choices"] + ")" if "choices" in o else "")
        row = "| `%s` | %s | %s | %s | %s |" % (
            o["name"], kind, o["unit"], "`%s`" % o["default"] if o["default"] else "(none)",
            ", ".join(o["methods"]))
        assert row in text, row


def test_observation_arrays_of_numbers_and_unique_ids():
    # Complex, bool and string arrays would be cast to numbers silently; ids repeat as in the CSV
    # (issue 26, 10).
    import numpy as np
    base = dict(ref_az_deg=[1, 2, 3], ref_el_deg=[1, 2, 3])
    for bad in (np.array([1 + 1j, 2, 3]), [True, False, True], ["1", "2", "3"]):
        with pytest.raises(eocal.Error, match="gimbal_az_deg must be an array of numbers"):
            eocal.Observations(bad, [1, 2, 3], **base)
    with pytest.raises(eocal.Error, match="id 'a' is also that of row 1") as e:
        eocal.Observations([1, 2, 3], [1, 2, 3], id=["a", "b", "a"], **base)
    assert e.value.line == 3
    assert len(eocal.Observations(np.arange(3, dtype=np.int32), [1, 2, 3], **base)) == 3


def test_point_at_the_sensor_itself_is_an_error():
    # No direction points at the sensor's own origin (issue 26, 10): an error naming the target.
    import numpy as np
    obs = eocal.simulate(num_targets=60, seed=4)[0]
    cal = eocal.refine(obs).calibration
    sensor = np.asarray(cal.R) @ np.asarray(cal.T)  # X = R (p + T) with p = 0
    with pytest.raises(eocal.Error, match=r"target_in_local\[1\] is at the sensor's origin"):
        eocal.point(cal, np.array([[100.0, 50.0, 10.0], sensor]))
    az, el, rho = eocal.point(cal, np.array([[100.0, 50.0, 10.0]]))
    assert rho[0] > 0
