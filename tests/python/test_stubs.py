# SPDX-License-Identifier: MIT
"""The shipped type stubs declare every public name of the extension (and of the package)."""
import ast
import inspect
from pathlib import Path

import dualmotor
from dualmotor import _dualmotor

STUB = Path(dualmotor.__file__).with_name("_dualmotor.pyi")


def _stub_names():
    tree = ast.parse(STUB.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            names = set()
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef):
                    names.add(sub.name)
                elif isinstance(sub, ast.AnnAssign) and isinstance(sub.target, ast.Name):
                    names.add(sub.target.id)
            members[node.name] = names
    return top, members


def test_stub_is_shipped_with_the_marker():
    assert STUB.is_file(), STUB
    assert STUB.with_name("py.typed").is_file()


def test_every_public_name_is_in_the_stub():
    top, members = _stub_names()
    public = [n for n in dir(_dualmotor) if not n.startswith("_")]
    missing = [n for n in public if n not in top]
    assert not missing, f"not in {STUB.name}: {missing} (run scripts/gen_stubs.py)"
    for name, cls in inspect.getmembers(_dualmotor, inspect.isclass):
        attrs = [a for a in cls.__dict__ if not a.startswith("_")]
        lost = [a for a in attrs if a not in members.get(name, set())]
        assert not lost, f"{name}: {lost} not in the stub"


def test_package_reexports_the_extension():
    for n in dir(_dualmotor):
        if not n.startswith("_"):
            assert getattr(dualmotor, n) is getattr(_dualmotor, n)
    assert dualmotor.__version__ == (Path(__file__).resolve().parents[2] / "VERSION").read_text().strip()


def test_stub_is_up_to_date_with_the_built_module():
    import importlib.util

    script = Path(__file__).resolve().parents[2] / "scripts" / "gen_stubs.py"
    spec = importlib.util.spec_from_file_location("gen_stubs", script)
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert gen.generate(_dualmotor) == STUB.read_text(), "run scripts/gen_stubs.py"
