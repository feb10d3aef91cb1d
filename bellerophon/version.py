"""The installed package's version (``0+unknown`` when running from a source tree that is not
installed), read from its metadata on first use only."""
import functools


@functools.cache
def package_version():
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("bellerophon")
    except PackageNotFoundError:
        return "0+unknown"
