"""The package's surface: every public name documented, numpydoc sections on the main calls, the
type stubs and py.typed shipped in the installed package, and the stubs naming what exists."""

from __future__ import annotations

import ast
import pathlib

import stancekit as sk

MAIN = [
    sk.stability_polygon,
    sk.force_limited_polygons,
    sk.kappa_gamma,
    sk.read_library,
    sk.precompute,
    sk.Stance.from_file,
    sk.Stance.from_dict,
    sk.Motion.from_file,
    sk.Robot.from_urdf,
    sk.Robot.mass_matrix,
    sk.Morph.edges,
]


def test_every_public_name_is_documented():
    for name in sk.__all__:
        obj = getattr(sk, name)
        if name in ("__version__", "errors"):
            continue
        assert obj.__doc__ and obj.__doc__.strip(), name


def test_main_calls_have_numpydoc_sections():
    for f in MAIN:
        doc = f.__doc__
        assert "Parameters\n----------" in doc and "Returns\n-------" in doc, f.__name__


def test_stubs_and_py_typed_ship_and_match():
    root = pathlib.Path(sk.__file__).parent
    assert (root / "py.typed").exists()
    stub = root / "_stancekit.pyi"
    tree = ast.parse(stub.read_text())
    names = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    from stancekit import _stancekit

    public = {n for n in dir(_stancekit) if not n.startswith("_")}
    assert public <= names | {"__version__"}, public - names
    # Every stubbed method exists on its class.
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for m in cls.body:
            if isinstance(m, ast.FunctionDef) and not m.name.startswith("__"):
                assert hasattr(getattr(_stancekit, cls.name), m.name), f"{cls.name}.{m.name}"
