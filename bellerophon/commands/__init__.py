"""One module per command of ``bellerophon``: its arguments (``add_arguments``), its one-line
``HELP`` and ``run(args)``, which reads the arguments, calls the library and prints. Nothing in
the library below reads ``argparse`` arguments or prints a summary.

:data:`COMMANDS` is the table that ``bellerophon/cli.py`` builds the command line from, in the
order ``bellerophon --help`` lists them; command ``NAME`` lives in module ``NAME`` without its
hyphens (``warm-up``: :mod:`.warmup`).
"""
COMMANDS = ("nominal", "montecarlo", "sweep", "steer", "trim", "modes", "margins", "report", "warm-up", "info")
