"""The documentation matches the code: docs/model.md numbers its sections once and in order, every
section that the package, the tests, the README or the pages cite exists, docs/README.md indexes
every page, and every module, file and function a page names exists."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
PACKAGE = ROOT / "bellerophon"

HEADING = re.compile(r"^(#{2,3}) (\d+)(?:\.(\d+))?\.? ")
CITATION = re.compile(r"§ ?(\d+(?:\.\d+)*)(?:\s?[–-]\s?§?(\d+(?:\.\d+)*))?(?: point (\d+))?")
NAMED_DOC = re.compile(r"(?:docs/)?([a-z_]+\.md)`?\s*$")
#: the words that end a citation of another work's section ("Nelson §5.3"), seen right before "§"
EXTERNAL = re.compile(r"(Nelson|Vallado|Lifshitz|Mechanics|Flight,|TR8350\.2|\(2008\)|Analysis\*,|issue \d+)\W*$")
NUMBERED_PAGES = ("model.md", "aircraft_data.md")
CITING = sorted([*PACKAGE.rglob("*.py"), *(ROOT / "tests").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py"),
                 *(ROOT / "notebooks").glob("*.ipynb"), ROOT / "README.md", *DOCS.glob("*.md")])


def _lines(path):
    """The lines of a page outside its fenced code blocks."""
    fenced = False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced:
            yield number, line


def _sections(page):
    """[(section, subsection or None)] of a page's numbered headings, in order."""
    found = []
    for _, line in _lines(DOCS / page):
        m = HEADING.match(line)
        if m:
            level, top, sub = m.groups()
            assert (len(level) == 3) == (sub is not None), f"{page}: heading level and number disagree: {line}"
            found.append((int(top), None if sub is None else int(sub)))
    return found


def _section_ids(page):
    return {f"{top}" if sub is None else f"{top}.{sub}" for top, sub in _sections(page)}


@pytest.mark.parametrize("page", NUMBERED_PAGES)
def test_sections_are_numbered_once_and_in_order(page):
    found = _sections(page)
    tops = [top for top, sub in found if sub is None]
    assert tops == list(range(tops[0], tops[0] + len(tops))), tops
    for top, sub in found:
        assert top in tops, f"§{top}.{sub} has no §{top}"
    for top in tops:
        subs = [sub for t, sub in found if t == top and sub is not None]
        assert subs == list(range(subs[0] if subs else 0, (subs[0] if subs else 0) + len(subs))), (top, subs)
        assert not subs or subs[0] in (0, 1), (top, subs)
    order = [(top, -1 if sub is None else sub) for top, sub in found]
    assert order == sorted(order)


def _citations():
    """(file, line, page, section) of every section citation: ``docs/model.md §8.3`` or a bare
    ``§8.3`` (a numbered page cites itself; everything else cites the model reference). The words
    before a citation that opens a line are the end of the line above."""
    for path in CITING:
        own = path.name if path.parent == DOCS and path.name in NUMBERED_PAGES else "model.md"
        previous = ""
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for m in CITATION.finditer(line):
                before = line[:m.start()]
                if not before.strip(" #*(\"'"):
                    before = previous + " " + before
                if EXTERNAL.search(before):
                    continue
                named = NAMED_DOC.search(before)
                page = named.group(1) if named else own
                first, last, point = m.groups()
                yield path.relative_to(ROOT), number, page, first, point
                if last:
                    yield path.relative_to(ROOT), number, page, last, None
            previous = line


def _points(page, section):
    """The numbers of the numbered items ("1. ", "2. ") in the body of a section of a page."""
    points, inside = set(), False
    for _, line in _lines(DOCS / page):
        m = HEADING.match(line)
        if m:
            inside = ".".join(filter(None, m.groups()[1:])) == section
        elif inside and re.match(r"\d+\. ", line):
            points.add(int(line.split(".")[0]))
    return points


def test_every_cited_section_and_point_exists():
    """A citation names a section of its page and, as "§1.1 point 2", a numbered item of it."""
    ids = {page: _section_ids(page) for page in NUMBERED_PAGES}
    missing = [f"{file}:{line}: {page} §{section}" for file, line, page, section, _ in _citations()
               if section not in ids.get(page, ())]
    missing += [f"{file}:{line}: {page} §{section} point {point}" for file, line, page, section, point in _citations()
                if point and int(point) not in _points(page, section)]
    assert not missing, "\n".join(missing)


def test_citations_are_found():
    """The citation scan sees the package's citations (a guard on the scan itself)."""
    cited = {(str(file), section) for file, _, page, section, _ in _citations() if page == "model.md"}
    assert ("bellerophon/core/state.py", "16.4") in cited
    assert ("bellerophon/core/linear_tangent.py", "10.2") in cited


def test_the_index_lists_every_page():
    index = (DOCS / "README.md").read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\(([\w.-]+\.md)\)", index))
    assert linked == {p.name for p in DOCS.glob("*.md") if p.name != "README.md"}


PATH = re.compile(r"(?<![\w/.-])((?:[\w-]+/)+(?:[\w*-]+\.(?:py|toml|csv|md|ipynb|json))?)(?![\w/-])")
BARE_MODULE = re.compile(r"`([a-z_0-9]+\.py)`")
DOTTED = re.compile(r"(?<![\w.])(bellerophon(?:\.[A-Za-z_]\w*)+)")
TOP_DIRS = ("bellerophon", "tests", "trajectories", "campaigns", "notebooks", "benchmarks", "docs", "core", "flight",
            "vehicle", "params", "linear", "results", "montecarlo", "studies", "analysis", "figures", "report",
            "commands")


def _exists(name):
    """A repository path, or a package path without its ``bellerophon/`` (``core/state.py``)."""
    return any(list(base.glob(name)) for base in (ROOT, PACKAGE))


def _defines(path, name):
    """Whether a module's source defines ``name`` at its top level."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.name == name:
            return True
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == name for t in targets):
                return True
        if isinstance(node, (ast.Import, ast.ImportFrom)) and any((a.asname or a.name) == name for a in node.names):
            return True
    return False


def _dotted_exists(dotted):
    """``bellerophon.a.b`` is a package or module, or ``bellerophon.a.b.name`` names a top-level
    definition of one (a name of ``bellerophon`` itself is one of its lazy ``_LAZY`` entries)."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        base = ROOT.joinpath(*parts[:n])
        module = base / "__init__.py" if base.is_dir() else base.with_suffix(".py")
        if module.is_file():
            rest = parts[n:]
            if not rest:
                return True
            if len(rest) == 1 and (_defines(module, rest[0]) or rest[0] in _lazy_names(module)):
                return True
            return len(rest) == 2 and _defines(module, rest[0])      # a method or attribute: its class
    return False


def _lazy_names(module):
    """The names a package's ``__init__`` imports on first use (its ``_LAZY`` or ``_HOME`` table)."""
    tree = ast.parse(module.read_text(encoding="utf-8"))
    for node in tree.body:
        if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict)
                and any(isinstance(t, ast.Name) and t.id in ("_LAZY", "_HOME") for t in node.targets)):
            return {k.value for k in node.value.keys if isinstance(k, ast.Constant)}
    return set()


def _named_paths(page):
    """(line, name, exists) of every path, module file and dotted name a page names. A bare
    ``name.py`` is in the last folder its paragraph named by its full path (``bellerophon/montecarlo/``
    then ``runner.py``; a table headed ``tests/core/``), else anywhere in the package or the tests."""
    folder = None
    for number, line in _lines(page):
        if not line.strip():
            folder = None
        found = sorted([(m.start(), "path", m.group(1)) for m in PATH.finditer(line)]
                       + [(m.start(), "bare", m.group(1)) for m in BARE_MODULE.finditer(line)]
                       + [(m.start(), "dotted", m.group(1)) for m in DOTTED.finditer(line)])
        for _, kind, name in found:
            if kind == "path" and name.split("/")[0] in TOP_DIRS:
                yield number, name, _exists(name.rstrip("/"))
                folder = name if name.endswith("/") and name.count("/") > 1 else folder
            elif kind == "bare":
                yield number, name, (_exists(folder + name) if folder else
                                     any(PACKAGE.rglob(name)) or any((ROOT / "tests").rglob(name)))
            elif kind == "dotted":
                yield number, name, _dotted_exists(name)


@pytest.mark.parametrize("page", sorted(str(p.relative_to(ROOT)) for p in [*DOCS.glob("*.md"), ROOT / "README.md"]))
def test_every_named_module_and_file_exists(page):
    missing = [f"{page}:{number}: {name}" for number, name, ok in _named_paths(ROOT / page) if not ok]
    assert not missing, "\n".join(missing)


def test_the_package_layout_lists_every_package_and_top_level_module():
    text = (DOCS / "model.md").read_text(encoding="utf-8")
    layout = text[text.index("## Package layout"):text.index("## 0. ")]
    names = {f"`{p.parent.name}/`" for p in PACKAGE.glob("*/__init__.py")}
    names |= {f"`{p.name}`" for p in PACKAGE.glob("*.py")}
    assert not {name for name in names if name not in layout}
