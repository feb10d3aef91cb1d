"""Shared test helpers: this folder is on ``sys.path`` (pytest's rootdir conftest), so a test in any
sub-folder imports :mod:`synthetic` directly."""
