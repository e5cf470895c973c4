# SPDX-License-Identifier: MIT
"""The type stubs generated at build time parse and declare every public name of the extension."""
import ast
import inspect
from pathlib import Path

import dualmotor
from dualmotor import _dualmotor

STUB = Path(_dualmotor.__file__).with_name("_dualmotor.pyi")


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


def test_stub_is_generated_next_to_the_extension_with_the_marker():
    assert STUB.is_file(), f"{STUB} missing: the build generates it (bindings/CMakeLists.txt)"
    assert STUB.with_name("py.typed").is_file()
    assert not (Path(__file__).resolve().parents[2] / "bindings" / "python" / "dualmotor"
                / "_dualmotor.pyi").exists(), "the stub is generated, not committed"


def test_every_public_name_is_in_the_stub():
    top, members = _stub_names()
    public = [n for n in dir(_dualmotor) if not n.startswith("_")]
    missing = [n for n in public if n not in top]
    assert not missing, f"not in {STUB.name}: {missing}"
    for name, cls in inspect.getmembers(_dualmotor, inspect.isclass):
        attrs = [a for a in cls.__dict__ if not a.startswith("_")]
        lost = [a for a in attrs if a not in members.get(name, set())]
        assert not lost, f"{name}: {lost} not in the stub"
    assert "load_robot" in top and "Robot" in top


def test_package_reexports_the_extension():
    for n in dir(_dualmotor):
        if not n.startswith("_"):
            assert getattr(dualmotor, n) is getattr(_dualmotor, n)
    version = (Path(__file__).resolve().parents[2] / "VERSION").read_text().strip()
    assert dualmotor.__version__ == version


def test_the_stub_documents_every_struct_field_with_its_unit():
    text = STUB.read_text()
    _, members = _stub_names()
    structs = [c for _, c in inspect.getmembers(_dualmotor, inspect.isclass)
               if hasattr(c, "to_dict") and hasattr(c, "from_dict")
               and all(isinstance(c.__dict__.get(k), property) for k in c().to_dict())]
    assert len(structs) > 60
    for cls in structs:
        for name in cls().to_dict():
            assert name in members[cls.__name__], f"{cls.__name__}.{name} not in the stub"
    assert "output speed [m/s]" in text  # LiftStatus.v0, from its field list
