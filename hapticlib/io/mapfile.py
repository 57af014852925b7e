"""A stable map as a CSV file: :func:`~hapticlib.verify.maps.map_columns` for the header,
:func:`~hapticlib.verify.maps.map_rows` for the rows (one a coupling and map), in the logs'
fixed format (:func:`hapticlib.io.logs.csv_bytes`)."""

from __future__ import annotations

from ..verify.maps import map_columns, map_rows
from .logs import csv_bytes

__all__ = ["map_csv_bytes"]


def map_csv_bytes(maps) -> bytes:
    """The CSV of ``maps`` (:class:`~hapticlib.verify.maps.StableMap`, one run's)."""
    return csv_bytes(map_columns(maps), map_rows(maps))
