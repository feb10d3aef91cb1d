"""What the command-line benchmarks share: the repository root, the environment that makes a
``python -m bellerophon`` subprocess run this tree's package, and the optional JSON output."""
import json
import os
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def cli_env():
    """``os.environ`` with the repository first on ``PYTHONPATH``."""
    return dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def write_json(path, data):
    """Write ``data`` as indented JSON to ``path`` (its directory created); nothing for None."""
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(data, indent=2) + "\n")
