"""data/: the manifest's checksums, sidecars, and byte-identical regeneration."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hapticlib.io.logs import atomic_write, csv_bytes, read_csv, sha256
from hapticlib.report import experiments as ex
from hapticlib.report.regenerate import build

DATA = Path(__file__).resolve().parents[1] / "data"


def test_manifest_lists_every_file_with_its_checksum():
    manifest = json.loads((DATA / "MANIFEST.json").read_text())
    listed = {f["path"] for f in manifest["files"]}
    on_disk = {str(p.relative_to(DATA)) for p in DATA.rglob("*") if p.is_file() and p.name != "MANIFEST.json"}
    assert listed == on_disk
    for f in manifest["files"]:
        data = (DATA / f["path"]).read_bytes()
        assert sha256(data) == f["sha256"], f["path"]
        assert len(data) == f["bytes"] and f["produced_by"]


def test_every_log_has_a_sidecar_that_says_what_produced_it():
    for csv in sorted((DATA / "experiments").glob("*.csv")):
        side = json.loads(csv.with_suffix(".json").read_text())
        assert side["sha256"] == sha256(csv.read_bytes())
        assert side["produced_by"].startswith("python -m hapticlib experiments regenerate")
        assert side["seed"] == ex.SEED and side["hapticlib_version"]
        assert side["design_model"]["ground_damping"] == 5.0          # the nominal design model
        assert side["stand_in"]["ground_damping_Nspm"] == ex.TRUE_GROUND_DAMPING
        cols, rows = read_csv(csv)
        assert cols == side["columns"] and rows.shape[0] == side["rows"]


def test_regenerating_one_experiment_gives_the_stored_bytes(tmp_path):
    fresh = build(["exploration"], progress=False)
    assert len(fresh) == 4
    for b in fresh:
        assert b.csv == (DATA / "experiments" / b.csv_name).read_bytes(), b.csv_name
        assert b.sidecar == (DATA / "experiments" / (b.csv_name[:-4] + ".json")).read_bytes()


def test_check_names_a_file_that_differs(tmp_path):
    # a copy of data/ with one log altered: --check (on that experiment) exits 1 and names it
    work = tmp_path / "data"
    for p in DATA.rglob("*"):
        if p.is_file():
            (work / p.relative_to(DATA)).parent.mkdir(parents=True, exist_ok=True)
            (work / p.relative_to(DATA)).write_bytes(p.read_bytes())
    target = work / "experiments" / "exploration_impedance_display_impedance_env.csv"
    target.write_bytes(target.read_bytes().replace(b"e-", b"e+", 1))
    cmd = [sys.executable, "-m", "hapticlib", "experiments", "regenerate", "--check", "--data", str(work), "--only", "exploration"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 1
    assert "exploration_impedance_display_impedance_env.csv" in r.stderr
    # regenerating repairs it, and then the check passes
    ok = subprocess.run(cmd[:5] + ["--data", str(work), "--only", "exploration"], capture_output=True, text=True)
    assert ok.returncode == 0
    assert subprocess.run(cmd, capture_output=True, text=True).returncode == 0


def test_bad_data_folder_is_a_usage_error():
    r = subprocess.run([sys.executable, "-m", "hapticlib", "experiments", "regenerate", "--check", "--data", "/no/such/dir"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_largest_and_smallest_stable():
    v = np.array([1.0, 2.0, 3.0, 4.0])
    assert ex.largest_stable(v, [1, 1, 0, 1]) == 2.0
    assert ex.largest_stable(v, [1, 1, 1, 1]) == 4.0
    assert np.isnan(ex.largest_stable(v, [0, 1, 1, 1]))
    assert ex.smallest_stable(v, [0, 1, 0, 1]) == 4.0
    assert ex.smallest_stable(v, [1, 1, 1, 1]) == 1.0
    assert np.isnan(ex.smallest_stable(v, [1, 1, 1, 0]))


def test_logs_are_written_atomically(tmp_path):
    p = tmp_path / "x.csv"
    atomic_write(p, b"old")
    with pytest.raises(ValueError):
        atomic_write(p, csv_bytes(["a", "b"], np.zeros((2, 3))))  # bad shape: nothing written
    assert p.read_bytes() == b"old"
    assert not [q for q in tmp_path.iterdir() if q.name != "x.csv"]
