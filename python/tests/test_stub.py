import ast
from pathlib import Path

from rl_driving import _native

STUB = Path(__file__).resolve().parents[1] / "rl_driving" / "_native.pyi"


def test_the_type_stub_declares_what_the_native_module_has():
    tree = ast.parse(STUB.read_text())
    declared = {n.name: n for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    public = {name for name in dir(_native) if not name.startswith("_")}
    assert set(declared) == public
    for name, node in declared.items():
        if isinstance(node, ast.ClassDef):
            methods = {f.name for f in node.body if isinstance(f, ast.FunctionDef)}
            actual = {m for m in vars(getattr(_native, name)) if not m.startswith("_")}
            assert methods - {"__init__", "__copy__", "__deepcopy__"} == actual, name
