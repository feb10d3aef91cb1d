"""The numba cache directory is named after every source the machine code depends on
(``core/_jit.py``): an edit in the core, in the input types or in a constant starts a new cache."""
import ast
import shutil

from bellerophon.core import _jit


def _copy(tmp_path):
    """Copies of the compiled sources under ``tmp_path``, in the same order, and their paths."""
    copies = []
    for i, path in enumerate(_jit.COMPILED_SOURCES):
        folder = tmp_path / str(i)
        folder.mkdir()
        copies.append(folder / path.name)
        shutil.copyfile(path, copies[-1])
    return copies


def test_an_edited_constant_changes_the_cache_directory(tmp_path):
    copies = _copy(tmp_path)
    assert _jit.cache_dir(copies) == _jit.cache_dir()
    constants = next(p for p in copies if p.name == "constants.py")
    text = constants.read_text()
    assert "G0 = 9.80665" in text
    constants.write_text(text.replace("G0 = 9.80665", "G0 = 9.81"))
    assert _jit.cache_dir(copies) != _jit.cache_dir()


def test_every_module_the_core_imports_from_the_package_is_hashed():
    core = _jit._HERE
    hashed = {p.resolve() for p in _jit.COMPILED_SOURCES}
    for path in core.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level >= 2:
                target = core.parent.joinpath(*(node.module or "").split(".")).with_suffix(".py")
                assert target.resolve() in hashed, f"{path.name} imports {node.module}, which is not hashed"
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                assert not any(n.startswith("bellerophon.") and not n.startswith("bellerophon.core")
                               for n in names), f"{path.name} imports {names} by absolute path"
