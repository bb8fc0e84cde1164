"""The sweep package's public API is documented (every parameter named in its docstring)
and importing it loads neither Dask nor pyarrow nor matplotlib."""

import importlib
import inspect
import subprocess
import sys

import pytest

import rollerblader.sweep as sweep


def public():
    for name in sweep.__all__:
        obj = getattr(sweep, name)
        yield name, obj
        if inspect.isclass(obj):
            for meth, fn in vars(obj).items():
                if inspect.isfunction(fn) and not meth.startswith("_"):
                    yield f"{name}.{meth}", fn


@pytest.mark.parametrize("name, obj", list(public()), ids=lambda v: str(v)[:50])
def test_public_names_are_documented(name, obj):
    doc = inspect.getdoc(obj)
    assert doc and len(doc) > 20, f"{name} has no docstring"
    if inspect.isfunction(obj):
        for p in inspect.signature(obj).parameters.values():
            if p.name in ("self", "cls") or p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
                continue
            assert p.name in doc, f"{name}: parameter {p.name!r} is not documented"


def test_importing_the_package_is_light():
    code = ("import sys, rollerblader.sweep, rollerblader.cli.sweep; "
            "print(sorted(m for m in ('distributed', 'dask', 'pyarrow', 'pandas', "
            "'matplotlib', 'numba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_every_module_is_importable():
    for m in ("engine", "params", "plot", "run", "spec", "store"):
        importlib.import_module(f"rollerblader.sweep.{m}")
