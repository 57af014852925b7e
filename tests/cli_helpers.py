"""Shared helpers of the command-line tests."""

from hapticlib.cli import main


def call(capsys, argv):
    """``main(argv)`` in-process: ``(status, stdout, stderr)``."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own exits (--help); a bad input must not get here
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def assert_usage_error(status, out, err, *needles):
    """Exit 2, nothing on stdout, exactly one line on stderr that names the problem."""
    assert status == 2, (status, out, err)
    assert out == ""
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, err
    for needle in needles:
        assert needle.lower() in err.lower(), (needle, err)
