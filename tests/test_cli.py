"""The command line, ``python -m hapticlib`` (hapticlib.cli).

A few cases run in a real subprocess (the JSON parses, exit 0, the summary has units); the
many bad-input cases call :func:`hapticlib.cli.main` in-process. Every number the CLI prints is
checked against the library called directly, never against a typed number; the paper's
figures appear only as sanity bounds, each with its section.
"""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import assert_usage_error, call

from hapticlib import paper
from hapticlib.design.admittance import design_admittance
from hapticlib.design.couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from hapticlib.design.impedance import design_impedance
from hapticlib.design.zwidth import admittance_report, impedance_report
from hapticlib.io.devicefile import load_device

HBFD_FILE = Path(__file__).resolve().parents[1] / "data" / "devices" / "hbfd.toml"
HBFD = str(HBFD_FILE)
NYQUIST = math.pi / 1e-3  # rad/s, T = 1 ms (section V)

# The four verbs with a valid set of options (the paper's numbers, sections V-VI).
VERBS = {
    "design impedance": ["design", "impedance", HBFD, "--bc", "100"],
    "zwidth impedance": ["zwidth", "impedance", HBFD, "--kc", "50e3", "--bc", "100"],
    "design admittance": ["design", "admittance", HBFD, "--kp", "50e3", "--kd", "100", "--ratio", "50"],
    "zwidth admittance": ["zwidth", "admittance", HBFD, "--kp", "50e3", "--kd", "100", "--mc", "8", "--bc", "400"],
    "verify impedance": ["verify", "impedance", HBFD, "--kc", "50e3", "--bc", "100"],
    "verify admittance": ["verify", "admittance", HBFD, "--kp", "50e3", "--kd", "100", "--mc", "31", "--bc", "1550"],
}
# Numeric options of each verb, and whether 0 is a valid value for it.
OPTIONS = {
    "design impedance": {"--bc": True, "--wmin": False},
    "zwidth impedance": {"--kc": True, "--bc": True, "--wmin": False},
    "design admittance": {"--kp": True, "--kd": True, "--ratio": False, "--wmin": False},
    "zwidth admittance": {"--kp": True, "--kd": True, "--mc": False, "--bc": False, "--wmin": False},
    "verify impedance": {"--kc": True, "--bc": True},
    "verify admittance": {"--kp": True, "--kd": True, "--mc": False, "--bc": False},
}
REQUIRED = {verb: [o for o in opts if o != "--wmin"] for verb, opts in OPTIONS.items()}
#: The verbs that evaluate the bounds on a frequency grid (--wmin, --n, --model).
GRID_VERBS = [v for v in VERBS if not v.startswith("verify")]


def with_option(verb, option, value):
    """The valid argv of ``verb`` with ``option`` set to ``value`` (``--opt=value`` form)."""
    argv = list(VERBS[verb])
    if option in argv:
        i = argv.index(option)
        del argv[i : i + 2]
    return argv + [f"{option}={value}"]


def without_option(verb, option):
    argv = list(VERBS[verb])
    i = argv.index(option)
    return argv[:i] + argv[i + 2 :]


def run_cli(args, cwd):
    """``python -m hapticlib ARGS`` in a fresh interpreter, in ``cwd``."""
    return subprocess.run(
        [sys.executable, "-m", "hapticlib", *args], cwd=cwd, capture_output=True, text=True, timeout=60
    )




@pytest.fixture(scope="module")
def device():
    return load_device(HBFD_FILE)


# --- real subprocess: JSON and the human summary -------------------------------------------


@pytest.fixture(scope="module")
def cli_json(tmp_path_factory):
    """The ``--json`` output of each verb, each from its own subprocess run in a tmp dir."""
    out = {}
    for verb, argv in VERBS.items():
        cwd = tmp_path_factory.mktemp(verb.replace(" ", "_"))
        res = run_cli(argv + ["--json"], cwd)
        assert res.returncode == 0, res.stderr
        assert res.stderr == ""
        assert res.stdout.endswith("\n") and res.stdout.count("\n") == 1, res.stdout  # one object, one line
        out[verb] = json.loads(res.stdout)
        assert isinstance(out[verb], dict)
        assert list(cwd.iterdir()) == []  # writes nothing in the working directory
    return out


def test_design_impedance_json_agrees_with_library(cli_json, device):
    got, ref = cli_json["design impedance"], design_impedance(device, 100.0)
    assert got["bc"] == 100.0
    assert got["kc_max"] == pytest.approx(ref.kc_max, rel=1e-12)
    # Section VI: k_c = 110 kN/m with b_c = 100 N*s/m "just barely exceeds" the bound.
    assert paper.KC1.accepts(got["kc_max"])


def test_zwidth_impedance_json_agrees_with_library(cli_json, device):
    got = cli_json["zwidth impedance"]
    rep = impedance_report(device, SpringDamperCoupling(50e3, 100.0))
    assert got["unconditionally_stable"] is rep.unconditionally_stable is True
    for key in ("k_max", "b_min", "m_min"):
        assert got[key] == pytest.approx(getattr(rep.figures, key), rel=1e-12), key
    # Section VI: k_max = 24.5 kN/m; free motion feels the device's 5 N*s/m and 5 kg (section V).
    assert paper.K_MAX.accepts(got["k_max"])
    assert paper.B_MIN.accepts(got["b_min"])
    assert paper.M_FREE_IMPEDANCE.accepts(got["m_min"])


def test_design_admittance_json_agrees_with_library(cli_json, device):
    got = cli_json["design admittance"]
    ref = design_admittance(device, PDController(50e3, 100.0), 50.0)
    assert got["mc_min"] == pytest.approx(ref.mc_min, rel=1e-12)
    assert got["bc_min"] == pytest.approx(ref.bc_min, rel=1e-12)
    assert got["bc_min"] == pytest.approx(50.0 * got["mc_min"], rel=1e-12)
    assert got["mc_min"] > 0


def test_zwidth_admittance_json_agrees_with_library(cli_json, device):
    got = cli_json["zwidth admittance"]
    rep = admittance_report(device, PDController(50e3, 100.0), MassDamperCoupling(8.0, 400.0))
    assert got["unconditionally_stable"] is rep.unconditionally_stable is False  # section VI: m_c = 8 kg is not enough
    for key in ("k_max", "b_min", "m_min"):
        assert got[key] == pytest.approx(getattr(rep.figures, key), rel=1e-12), key


def test_zwidth_json_keys_are_the_same_for_both_displays(cli_json):
    keys = {"unconditionally_stable", "k_max", "b_min", "m_min"}
    assert keys <= cli_json["zwidth impedance"].keys()
    assert keys <= cli_json["zwidth admittance"].keys()
    assert isinstance(cli_json["zwidth admittance"]["unconditionally_stable"], bool)


def test_human_summary_in_subprocess(tmp_path, device):
    res = run_cli(VERBS["design impedance"], tmp_path)
    assert res.returncode == 0 and res.stderr == ""
    ref = design_impedance(device, 100.0)
    assert f"{ref.kc_max:.6g} N/m" in res.stdout
    assert "N*s/m" in res.stdout and "rad/s" in res.stdout
    with pytest.raises(json.JSONDecodeError):
        json.loads(res.stdout)


def test_bad_input_in_subprocess(tmp_path):
    res = run_cli(["design", "impedance", HBFD, "--bc", "nan"], tmp_path)
    assert res.returncode == 2
    assert res.stdout == "" and "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1 and "--bc" in res.stderr


def test_help_in_subprocess(tmp_path):
    res = run_cli(["--help"], tmp_path)
    assert res.returncode == 0 and res.stderr == ""
    assert "N/m" in res.stdout and "rad/s" in res.stdout


# --- in-process: the other results -------------------------------------------------------------


def test_zwidth_admittance_stable_coupling(capsys, device):
    argv = ["zwidth", "admittance", HBFD, "--kp", "50e3", "--kd", "100", "--mc", "31", "--bc", "1550", "--json"]
    status, out, err = call(capsys, argv)
    assert status == 0 and err == ""
    got = json.loads(out)
    rep = admittance_report(device, PDController(50e3, 100.0), MassDamperCoupling(31.0, 1550.0))
    assert got["unconditionally_stable"] is rep.unconditionally_stable is True  # section VI
    assert got["m_min"] == pytest.approx(rep.figures.m_min, rel=1e-12)


def test_wmin_and_n_reach_the_library(capsys, device):
    status, out, _ = call(capsys, VERBS["design impedance"] + ["--wmin", "2.5", "--n", "300", "--json"])
    assert status == 0
    got, ref = json.loads(out), design_impedance(device, 100.0, 2.5, 300)
    assert (got["wmin"], got["n"]) == (2.5, 300)
    assert got["kc_max"] == pytest.approx(ref.kc_max, rel=1e-12)
    assert got["w_bind"] == pytest.approx(ref.w_bind, rel=1e-12)


@pytest.mark.parametrize("verb", VERBS)
def test_human_summary_has_units(capsys, verb):
    status, out, err = call(capsys, VERBS[verb])
    assert status == 0 and err == ""
    assert out.count("\n") >= 2
    for unit in ("N/m", "N*s/m"):
        assert unit in out
    assert ("kg" in out) or ("rad/s" in out)


def test_design_admittance_summary_numbers(capsys, device):
    _, out, _ = call(capsys, VERBS["design admittance"])
    ref = design_admittance(device, PDController(50e3, 100.0), 50.0)
    assert f"m_c = {ref.mc_min:.5g} kg" in out
    assert f"b_c = {ref.bc_min:.5g} N*s/m" in out


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["design", "--help"], ["zwidth", "--help"]] + [v.split() + ["--help"] for v in VERBS],
    ids=lambda a: " ".join(a),
)
def test_help_exits_0_and_mentions_units(capsys, argv):
    status, out, err = call(capsys, argv)
    assert status == 0 and err == ""
    assert any(unit in out for unit in ("N/m", "N*s/m", "kg", "rad/s")), out


# --- in-process: bad input ---------------------------------------------------------------------


BAD_NUMBERS = ["-1", "-0.5", "nan", "NaN", "inf", "-inf", "1e400", "abc", "", "1,5"]


@pytest.mark.parametrize(
    "verb, option",
    [(verb, option) for verb, opts in OPTIONS.items() for option in opts],
    ids=lambda x: x,
)
@pytest.mark.parametrize("value", BAD_NUMBERS)
def test_bad_numeric_option(capsys, verb, option, value):
    assert_usage_error(*call(capsys, with_option(verb, option, value)), option)


@pytest.mark.parametrize(
    "verb, option",
    [(verb, option) for verb, opts in OPTIONS.items() for option, zero_ok in opts.items() if not zero_ok],
    ids=lambda x: x,
)
def test_zero_where_a_positive_value_is_needed(capsys, verb, option):
    assert_usage_error(*call(capsys, with_option(verb, option, "0")), option)


@pytest.mark.parametrize("verb", VERBS)
def test_negative_value_in_separate_argument(capsys, verb):
    option = REQUIRED[verb][0]
    argv = list(VERBS[verb])
    argv[argv.index(option) + 1] = "-5"
    assert_usage_error(*call(capsys, argv), option)


@pytest.mark.parametrize("verb", GRID_VERBS)
@pytest.mark.parametrize("value", ["1", "0", "-3", "1.5", "1e4", "abc", "nan", "inf", ""])
def test_bad_grid_size(capsys, verb, value):
    assert_usage_error(*call(capsys, with_option(verb, "--n", value)), "--n")


@pytest.mark.parametrize("verb", GRID_VERBS)
@pytest.mark.parametrize("wmin", [repr(NYQUIST), "3141.6", "3200", "1e6"])
def test_wmin_at_or_above_nyquist(capsys, verb, wmin):
    assert float(wmin) >= NYQUIST
    assert_usage_error(*call(capsys, with_option(verb, "--wmin", wmin)), "wmin", "Nyquist")


def test_wmin_just_below_nyquist_is_accepted(capsys):
    status, _, err = call(capsys, with_option("design impedance", "--wmin", "3141.5"))
    assert status == 0 and err == ""


@pytest.mark.parametrize("verb", VERBS)
def test_missing_required_option(capsys, verb):
    for option in REQUIRED[verb]:
        assert_usage_error(*call(capsys, without_option(verb, option)), option, "required")


def test_missing_bc(capsys):
    assert_usage_error(*call(capsys, ["design", "impedance", HBFD]), "--bc")


@pytest.mark.parametrize("verb", VERBS)
def test_missing_device_argument(capsys, verb):
    argv = [a for a in VERBS[verb] if a != HBFD]
    assert_usage_error(*call(capsys, argv), "DEVICE.toml")


@pytest.mark.parametrize(
    "argv, needle",
    [
        ([], "VERB"),
        (["--json"], ""),
        (["frobnicate"], "frobnicate"),
        (["design"], "DISPLAY"),
        (["zwidth"], "DISPLAY"),
        (["design", "transmission", HBFD, "--bc", "100"], "transmission"),
        (["design", "impedance", HBFD, "--bc", "100", "--frob", "1"], "--frob"),
        (["design", "impedance", HBFD, "--bc", "100", "extra.toml"], "extra.toml"),
    ],
    ids=["no verb", "option only", "unknown verb", "design alone", "zwidth alone", "unknown display",
         "unknown option", "extra argument"],
)
def test_bad_verb(capsys, argv, needle):
    assert_usage_error(*call(capsys, argv), needle)


def test_kc_and_bc_both_zero(capsys):
    argv = ["zwidth", "impedance", HBFD, "--kc", "0", "--bc", "0"]
    assert_usage_error(*call(capsys, argv), "k_c", "b_c", "zero")


@pytest.mark.parametrize("verb", ["design admittance", "zwidth admittance"])
def test_kp_and_kd_both_zero(capsys, verb):
    argv = list(VERBS[verb])
    for option in ("--kp", "--kd"):
        argv[argv.index(option) + 1] = "0"
    assert_usage_error(*call(capsys, argv), "k_p", "k_d", "zero")


# --- bad device files --------------------------------------------------------------------------


GOOD_TOML = HBFD_FILE.read_text(encoding="utf-8")
BAD_FILES = {
    "malformed TOML": ("masses = [0.2, 2.3,\nsample_time = = 1\n", "malformed TOML"),
    "unknown key": (GOOD_TOML + "\nmas = 3.0\n", "'mas'"),
    "negative mass": (GOOD_TOML.replace("[0.2, 2.3, 2.0, 0.5]", "[0.2, 2.3, -2.0, 0.5]"), "masses[2]"),
    "nan stiffness": (GOOD_TOML.replace("[130e3, 84e3, 874e3]", "[130e3, nan, 874e3]"), "stiffness[1]"),
    "missing key": (GOOD_TOML.replace("sample_time = 0.001", ""), "sample_time"),
    "empty file": ("", "missing required key"),
}


@pytest.mark.parametrize("verb", ["design impedance", "zwidth admittance"])
@pytest.mark.parametrize("case", BAD_FILES)
def test_bad_device_file(capsys, tmp_path, verb, case):
    text, needle = BAD_FILES[case]
    path = tmp_path / "device.toml"
    path.write_text(text, encoding="utf-8")
    before = path.read_bytes()
    argv = [str(path) if a == HBFD else a for a in VERBS[verb]]
    assert_usage_error(*call(capsys, argv), "device.toml", needle)
    assert path.read_bytes() == before


def test_missing_device_file(capsys, tmp_path):
    path = tmp_path / "nowhere.toml"
    assert_usage_error(*call(capsys, ["design", "impedance", str(path), "--bc", "100"]), "nowhere.toml", "no such")
    assert not path.exists()


def test_device_file_is_a_directory(capsys, tmp_path):
    assert_usage_error(*call(capsys, ["design", "impedance", str(tmp_path), "--bc", "100"]), str(tmp_path), "directory")


def test_device_file_not_utf8(capsys, tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(GOOD_TOML.replace('"HBFD"', '"HBFD \xe9"').encode("latin-1"))
    assert_usage_error(*call(capsys, ["design", "impedance", str(path), "--bc", "100"]), "UTF-8")


@pytest.mark.parametrize(
    "extra",
    [["--bc", "nan"], ["--bc", "100", "--wmin", "4000"], ["--bc", "100", "--n", "1"], ["--bc", "100", "--json"]],
    ids=["bad bc", "bad wmin", "bad n", "good call"],
)
def test_device_file_left_unchanged(capsys, tmp_path, extra):
    path = tmp_path / "hbfd.toml"
    shutil.copyfile(HBFD_FILE, path)
    before = path.read_bytes()
    call(capsys, ["design", "impedance", str(path), *extra])
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hbfd.toml"]


# --- extreme but finite values: an answer or a usage error, never a traceback --------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "impedance", HBFD, "--bc", "1e308"],
        ["design", "admittance", HBFD, "--kp", "1e300", "--kd", "1e300", "--ratio", "1e300"],
        ["zwidth", "admittance", HBFD, "--kp", "1e300", "--kd", "1e300", "--mc", "1e-300", "--bc", "1e300"],
        pytest.param(
            ["design", "admittance", HBFD, "--kp", "50e3", "--kd", "100", "--ratio", "1e-200"],
            id="tiny ratio",
        ),
        pytest.param(
            ["design", "impedance", HBFD, "--bc", "100", "--n", "10000000000000"],
            id="huge n",
        ),
    ],
    ids=lambda a: " ".join(a[3:]),
)
def test_extreme_values_never_traceback(capsys, argv):
    status, out, err = call(capsys, argv + ["--json"])
    if status == 0:
        json.loads(out)  # strict JSON: inf and nan are written as null
    else:
        assert_usage_error(status, out, err)


# --- the exact sampled loop: verify, and the check of every printed design ---------------------


def test_verify_json(cli_json):
    for verb in ("verify impedance", "verify admittance"):
        got = cli_json[verb]
        assert {"stable", "worst_radius", "worst_grasp", "environment"} <= got.keys()
        assert isinstance(got["stable"], bool) and got["stable"] == (got["worst_radius"] < 1)
        assert set(got["worst_grasp"]) == {"mass", "damping", "stiffness"}
        assert got["environment"] in ("pinned", "wall", "free_penalty", "free_constraint")
    assert cli_json["verify impedance"]["stable"] is True       # 50 kN/m, b_c = 100, no delay
    assert cli_json["verify admittance"]["stable"] is False     # (31 kg, 1550): a stiff passive grasp breaks it


def test_every_design_and_zwidth_reports_its_verification_and_precondition(cli_json):
    for verb in ("design impedance", "zwidth impedance", "design admittance", "zwidth admittance"):
        got = cli_json[verb]
        assert isinstance(got["verified"], bool) and isinstance(got["worst_radius"], float)
        assert got["verified"] == (got["worst_radius"] < 1)
        assert got["precondition"] is True and got["max_pole"] <= 1 + 1e-9
        assert got["model"] == "eq2"
    assert cli_json["design impedance"]["verified"] is True
    assert cli_json["design admittance"]["verified"] is False  # eq. (21)'s design, see the chapter


def test_an_unverified_design_gets_one_warning_line(capsys):
    status, out, err = call(capsys, ["design", "impedance", HBFD, "--bc", "1400"])
    assert status == 0 and err == ""
    warnings = [line for line in out.splitlines() if line.startswith("WARNING")]
    assert len(warnings) == 1 and "UNSTABLE in the exact sampled loop" in warnings[0]
    status, out, _ = call(capsys, ["design", "impedance", HBFD, "--bc", "100"])
    assert status == 0 and "WARNING" not in out


def test_delay_and_model_options(capsys):
    status, out, _ = call(capsys, ["verify", "impedance", HBFD, "--kc", "50e3", "--bc", "100", "--delay", "--json"])
    assert status == 0 and json.loads(out)["delay"] is True
    status, out, _ = call(capsys, ["design", "impedance", HBFD, "--bc", "100", "--model", "sampled", "--json"])
    got = json.loads(out)
    assert status == 0 and got["model"] == "sampled" and got["verified"] is True
    assert got["kc_max"] < 0.5 * cli_design_eq2(capsys)


def cli_design_eq2(capsys):
    return json.loads(call(capsys, ["design", "impedance", HBFD, "--bc", "100", "--json"])[1])["kc_max"]


@pytest.mark.parametrize("argv, needle", [
    (["design", "impedance", HBFD, "--bc", "100", "--model", "exact"], "--model"),
    (["zwidth", "impedance", HBFD, "--kc", "50e3", "--bc", "100", "--model", ""], "--model"),
    (["verify", "impedance", HBFD, "--kc", "nan", "--bc", "100"], "--kc"),
    (["verify", "admittance", HBFD, "--kp", "50e3", "--kd", "-1", "--mc", "8", "--bc", "400"], "--kd"),
    (["verify", "admittance", HBFD, "--kp", "50e3", "--kd", "100", "--mc", "8"], "--bc"),
    (["verify", "impedance", HBFD, "--kc", "0", "--bc", "0"], "zero"),
    (["verify", "impedance", HBFD, "--kc", "1e3", "--bc", "1", "--wmin", "1"], "--wmin"),
])
def test_bad_verify_and_model_options(capsys, argv, needle):
    assert_usage_error(*call(capsys, argv), needle)


def test_fidelity_json_lists_every_row_and_the_counts(tmp_path):
    root = Path(__file__).resolve().parents[1]
    r = subprocess.run([sys.executable, "-m", "hapticlib", "fidelity", "--json"], capture_output=True, text=True, cwd=root)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert {"item", "paper", "ours", "tolerance", "status", "kind", "note"} <= got["rows"][0].keys()
    assert {row["kind"] for row in got["rows"]} == {"figure", "input", "derived", "experiment"}
    assert sum(got["counts"].values()) == sum(row["kind"] != "input" for row in got["rows"])
    bad = subprocess.run([sys.executable, "-m", "hapticlib", "fidelity", "--data", str(tmp_path)], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
