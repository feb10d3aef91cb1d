"""No test asserts how long something took: on a loaded 2-core machine any bound of seconds
breaks. A test asserts behaviour (what happened, a marker the process leaves); a wait has a
deadline of a minute or more that fails only a hang; timings are printed by benchmarks/.

Read with :mod:`ast`: an ``assert`` comparing a clock reading (``time.perf_counter()``,
``time.monotonic()``, ``time.time()`` or a name computed from one) as the smaller side against
fewer than :data:`LIMIT_S` seconds is refused.
"""
import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
LIMIT_S = 30.0
CLOCKS = {"perf_counter", "perf_counter_ns", "monotonic", "monotonic_ns", "time", "time_ns"}


def _is_clock(node):
    f = node.func if isinstance(node, ast.Call) else None
    return (isinstance(f, ast.Attribute) and f.attr in CLOCKS and isinstance(f.value, ast.Name)
            and f.value.id == "time") or (isinstance(f, ast.Name) and f.id in CLOCKS - {"time"})


def _uses_clock(node, tainted):
    return any(_is_clock(n) or (isinstance(n, ast.Name) and n.id in tainted) for n in ast.walk(node))


def _tainted(scope):
    """Names in ``scope`` holding a clock reading or something computed from one (a
    difference, a list of differences)."""
    names, grew = set(), True
    while grew:
        before = len(names)
        for node in ast.walk(scope):
            if isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)) and node.value is not None \
                    and _uses_clock(node.value, names):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                names |= {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                    and node.func.attr in ("append", "extend") and isinstance(node.func.value, ast.Name) \
                    and any(_uses_clock(a, names) for a in node.args):
                names.add(node.func.value.id)
        grew = len(names) > before
    return names


def _seconds(node, constants):
    """The number ``node`` stands for (a literal or a module-level constant), else None."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        value = _seconds(node.operand, constants)
        return None if value is None else -value
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name):
        return constants.get(node.id)
    return None


def wall_clock_asserts(source, filename="<test>"):
    """``file:line`` of each assert bounding a clock reading by fewer than LIMIT_S seconds."""
    tree = ast.parse(source, filename)
    constants = {t.id: float(node.value.value) for node in tree.body if isinstance(node, ast.Assign)
                 and isinstance(node.value, ast.Constant) and type(node.value.value) in (int, float)
                 for t in node.targets if isinstance(t, ast.Name)}
    scopes = [n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    scopes.append(ast.Module(body=[n for n in tree.body if n not in scopes], type_ignores=[]))
    found = []
    for scope in scopes:
        tainted = _tainted(scope)
        for node in ast.walk(scope):
            if not isinstance(node, ast.Assert):
                continue
            for cmp in (n for n in ast.walk(node.test) if isinstance(n, ast.Compare)):
                sides = [cmp.left, *cmp.comparators]
                for op, small, big in zip(cmp.ops, sides, sides[1:]):
                    if isinstance(op, (ast.Gt, ast.GtE)):
                        small, big = big, small
                    elif not isinstance(op, (ast.Lt, ast.LtE)):
                        continue
                    bound = _seconds(big, constants)
                    if bound is not None and bound < LIMIT_S and _uses_clock(small, tainted):
                        found.append(f"{filename}:{node.lineno}")
    return sorted(set(found), key=lambda s: (s.rsplit(":", 1)[0], int(s.rsplit(":", 1)[1])))


def test_no_test_asserts_a_wall_clock_time():
    found = [hit for path in sorted(TESTS.rglob("*.py"))
             for hit in wall_clock_asserts(path.read_text(encoding="utf-8"), str(path.relative_to(TESTS)))]
    assert found == [], "wall-clock asserts (assert behaviour; time it in benchmarks/): " + ", ".join(found)


@pytest.mark.parametrize("source, refused", [
    ("import time\ndef test():\n    t0 = time.perf_counter()\n    f()\n    assert time.perf_counter() - t0 < 2.0\n", True),
    ("import time\ndef test():\n    t0 = time.monotonic()\n    f()\n    spent = time.monotonic() - t0\n"
     "    assert spent < 1.0, spent\n", True),
    ("import time\ndef test():\n    times = []\n    for _ in range(5):\n        t0 = time.perf_counter()\n"
     "        times.append(time.perf_counter() - t0)\n    assert sorted(times)[2] < 0.1\n", True),
    ("import time\nBUDGET = 3\ndef test():\n    t0 = time.time()\n    assert 0 < time.time() - t0 <= BUDGET\n", True),
    ("from time import perf_counter\ndef test():\n    t0 = perf_counter()\n    assert 8 > perf_counter() - t0\n", True),
    # a hang guard of a minute, a deadline, a lower bound (pacing) and a value the code reports
    ("import time\ndef test():\n    t0 = time.monotonic()\n    assert time.monotonic() - t0 < 60\n", False),
    ("import time\ndef test():\n    deadline = time.monotonic() + 5\n    assert time.monotonic() < deadline\n", False),
    ("import time\ndef test():\n    t0 = time.monotonic()\n    assert time.monotonic() - t0 >= 2.0\n", False),
    ("def test():\n    assert err.spent_s < 2.0\n", False),
], ids=["difference", "named", "list", "constant-chain", "from-import-reversed", "hang-guard", "deadline",
        "lower-bound", "reported"])
def test_the_guard_sees_wall_clock_asserts_and_lets_hang_guards_pass(source, refused):
    assert bool(wall_clock_asserts(source)) is refused
