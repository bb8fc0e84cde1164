"""Every public name is documented, and every parameter of a public function is named in
its docstring (NumPy style)."""

import importlib
import inspect

import pytest

MODULES = ["rollerblader", "rollerblader.simulation", "rollerblader.gaits",
           "rollerblader.model", "rollerblader.tracking", "rollerblader.hardware"]


def public_objects():
    for modname in MODULES:
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{modname}.{name}", obj


@pytest.mark.parametrize("qualname, obj", list(public_objects()), ids=lambda v: str(v)[:60])
def test_public_object_is_documented(qualname, obj):
    doc = inspect.getdoc(obj)
    assert doc and len(doc) > 20, f"{qualname} has no docstring"
    if inspect.isfunction(obj):
        for p in inspect.signature(obj).parameters.values():
            if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
                continue
            assert p.name in doc, f"{qualname}: parameter {p.name!r} is not documented"
