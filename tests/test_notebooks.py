"""Hygiene of the committed chapters: stored outputs that nbval can compare, nothing
machine-dependent in them, and every chapter asserting its numbers."""

import json
import re
from pathlib import Path

import pytest

BOOK = Path(__file__).resolve().parents[1] / "book"
NOTEBOOKS = sorted(BOOK.glob("*.ipynb"))
LEAK = re.compile(r"(/root/|/work/|/tmp/|/home/\w+/|\bat 0x[0-9a-f]{6,}|\d{4}-\d{2}-\d{2}[ T]\d{2}:\d{2}:\d{2})")


def outputs(nb):
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            for out in cell.get("outputs", []):
                yield cell, out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_chapter_is_committed_with_outputs_and_asserts(path):
    nb = json.loads(path.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code" and "".join(c["source"]).strip()]
    assert code and any(c.get("outputs") for c in code)
    assert any("assert" in "".join(c["source"]) for c in code)
    assert not any(o.get("output_type") == "error" for _, o in outputs(nb))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_machine_paths_addresses_or_timestamps_in_outputs(path):
    nb = json.loads(path.read_text())
    for _, out in outputs(nb):
        text = json.dumps(out.get("text", "")) + json.dumps(out.get("data", {}).get("text/plain", ""))
        text += json.dumps(out.get("data", {}).get("text/html", ""))
        m = LEAK.search(text)
        assert m is None, f"{path.name}: an output holds {m.group(0)!r}"


def test_every_chapter_is_in_the_table_of_contents():
    toc = (BOOK.parent / "_toc.yml").read_text()
    for path in NOTEBOOKS:
        assert f"book/{path.stem}" in toc, path.name
