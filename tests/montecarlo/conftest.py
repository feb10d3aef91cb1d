"""The small reference campaign (tests/data/small.toml: 16 runs, chunks of 2), flown once per test
session in this process (jobs=1): the table that every backend, subset and resume must equal."""
from pathlib import Path

import pytest

SMALL = Path(__file__).resolve().parents[1] / "data" / "small.toml"


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """(runs table, output directory) of the small campaign; tests read it and never write there."""
    from bellerophon.montecarlo import run_campaign

    out = tmp_path_factory.mktemp("reference")
    return run_campaign(SMALL, jobs_count=1, out_dir=out, progress=False), out
