"""``bellerophon warm-up``: compile the flight kernels into the numba cache before the first command.

In a fresh environment the first command that flies waits for numba to compile its kernels.
This compiles them ahead by flying what the commands fly: the shipped B1 in 6DOF and 3DOF with
its control margins (the launcher's kernels), and the 747 trimmed, flown and linearised (the
aircraft's, with a second of the Beech 99's propellers and of the RCAM's start from its file's
state), the two in separate processes side by side. Later commands load the machine code
from the cache that ``bellerophon info`` names; nothing else is written.
"""
HELP = "compile the launcher and aircraft kernels into the numba cache now, so that the first command starts fast"

PARTS = ("launcher", "aircraft")


def add_arguments(parser):
    parser.add_argument("--jobs", default="2", metavar="1|2",
                        help="processes: 2 compiles the launcher's and the aircraft's kernels side by side "
                             "(default), 1 one after the other in this process")


def warm(part):
    """Fly ``part`` ("launcher" or "aircraft") as the commands do, so that every kernel it calls is
    compiled into the cache (or loaded from it); the wall time it took [s]."""
    import time

    from bellerophon.vehicle import DEFAULT_VEHICLE_DIR, load_vehicle

    t0 = time.perf_counter()
    if part == "launcher":
        from bellerophon.flight.simulate import run_flight
        from bellerophon.linear.slices import margin_table

        launcher = load_vehicle()
        run_flight(launcher, history_dt=1.0)
        run_flight(launcher, history_dt=1.0, dof=3)
        margin_table(launcher, every_s=100.0)
    else:
        from bellerophon.flight.simulate import run_flight
        from bellerophon.flight.trim import trim
        from bellerophon.linear.aircraft import linearise
        from bellerophon.linear.modes import modes

        aircraft = load_vehicle(DEFAULT_VEHICLE_DIR.parent / "b747")
        run_flight(aircraft, history_dt=1.0)
        modes(linearise(aircraft, trim(aircraft)))
        # propellers (the rated-power density), and a start from the file's state (the RCAM)
        for name in ("beech99", "rcam"):
            run_flight(load_vehicle(DEFAULT_VEHICLE_DIR.parent / name, ["simulation.duration_s=1.0"]), history_dt=1.0)
    return time.perf_counter() - t0


def run(args):
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor

    from bellerophon.core._jit import cache_dir
    from bellerophon.errors import InputError

    if str(args.jobs).strip() not in ("1", "2"):
        raise InputError(None, "--jobs", f"1 or 2, got {args.jobs!r}")
    t0 = time.perf_counter()
    if int(args.jobs) == 1:
        seconds = [warm(part) for part in PARTS]
    else:
        with ProcessPoolExecutor(len(PARTS), mp_context=multiprocessing.get_context("spawn")) as pool:
            seconds = list(pool.map(warm, PARTS))
    print(", ".join(f"{part} kernels {s:.1f} s" for part, s in zip(PARTS, seconds))
          + f"; warm-up took {time.perf_counter() - t0:.1f} s")
    print(f"numba cache: {cache_dir()}")
    return 0
