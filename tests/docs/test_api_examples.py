"""docs/api.md is what the code does: its ```python blocks, run in order in one namespace from a
directory that holds the repository's vehicles and campaigns, pass their asserts; the page
documents every public name; ``import bellerophon`` loads none of the heavy libraries."""
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

import bellerophon

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "api.md"
BLOCK = re.compile(r"^```python\n(.*?)^```$", re.S | re.M)


def test_the_page_documents_every_public_name():
    text = PAGE.read_text(encoding="utf-8")
    assert not [name for name in bellerophon.__all__ if f"bellerophon.{name}" not in text]


def test_the_signatures_shown_are_the_functions_own():
    shown = re.findall(r"^\| `bellerophon\.(\w+)(\(.*?\))` \|", PAGE.read_text(encoding="utf-8"), re.M)
    assert len(shown) >= 5
    for name, signature in shown:
        assert str(inspect.signature(getattr(bellerophon, name))).replace("/, ", "") == signature, name


def test_every_public_name_resolves():
    assert all(getattr(bellerophon, name) is not None for name in bellerophon.__all__)
    assert set(bellerophon.__all__) <= set(dir(bellerophon))


def test_import_loads_no_heavy_library():
    code = ("import sys, bellerophon; bellerophon.__all__; "
            "print(sorted(m for m in ('numba', 'numpy', 'pandas', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.slow
def test_the_examples_run_in_order(tmp_path, monkeypatch):
    for name in ("trajectories", "campaigns"):
        (tmp_path / name).symlink_to(ROOT / name, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    blocks = BLOCK.findall(PAGE.read_text(encoding="utf-8"))
    assert len(blocks) >= 7
    namespace = {"__name__": "api_examples"}
    for i, block in enumerate(blocks, 1):
        exec(compile(block, f"docs/api.md block {i}", "exec"), namespace)
    assert (tmp_path / "out" / "api_campaign" / "runs.parquet").is_file()
