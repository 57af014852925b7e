"""Shared test set-up: the tests' own helper modules (cli_helpers, reference_loop) import
from this folder, and matplotlib draws off-screen."""

import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:  # pytest's rootdir-relative import mode puts it there too; be explicit
    sys.path.insert(0, HERE)
