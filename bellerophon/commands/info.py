"""``bellerophon info``: versions, JIT state and where the compiled code is cached."""
HELP = "package, numpy and numba versions; JIT state; numba cache directory"


def add_arguments(parser):
    """No arguments."""


def run(args):
    import sys

    import numba
    import numpy

    from bellerophon.core._jit import cache_dir
    from bellerophon.vehicle import DEFAULT_VEHICLE_DIR
    from bellerophon.version import package_version

    print(f"bellerophon {package_version()}")
    print(f"python {sys.version.split()[0]}, numpy {numpy.__version__}, numba {numba.__version__}")
    print(f"JIT {'disabled (NUMBA_DISABLE_JIT=1)' if numba.config.DISABLE_JIT else 'enabled'}; "
          f"numba cache: {cache_dir()}")
    print(f"default vehicle: {DEFAULT_VEHICLE_DIR}")
    return 0
