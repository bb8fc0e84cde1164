"""Every public function, class and method of the package documents each of its
parameters, in NumPy style, and documents no parameter it does not have.

The docstrings are parsed with ``numpydoc.docscrape``. Public means: a module whose path has
no component starting with ``_`` (``_generated.py`` and the private helpers are skipped),
and in it every name of ``__all__`` and every function or class defined at module level
whose name does not start with ``_``; in a class, every method it defines whose name does
not start with ``_``. A class documents its constructor: its ``Parameters`` (and, for a
dataclass or a NamedTuple, ``Attributes``) must name every argument. Private arguments
(``_name``) are left out. Numba kernels count as functions.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import pkgutil
import warnings

import pytest

numpydoc = pytest.importorskip("numpydoc.docscrape")

import rollerblader  # noqa: E402

SKIPPED_ARGS = {"self", "cls"}


def public_modules() -> list[str]:
    names = ["rollerblader"]
    for info in pkgutil.walk_packages(rollerblader.__path__, "rollerblader."):
        if any(part.startswith("_") for part in info.name.split(".")[1:]):
            continue                      # _generated, _io, _validation, ... are private
        names.append(info.name)
    return sorted(names)


def _is_kernel(obj) -> bool:
    return hasattr(obj, "py_func") and inspect.isfunction(obj.py_func)


def _signature_names(func) -> tuple[list[str], bool]:
    """Parameter names of ``func`` (self/cls left out) and whether it takes *args/**kwargs."""
    target = func.py_func if _is_kernel(func) else func
    names, star = [], False
    for p in inspect.signature(target).parameters.values():
        if p.name in SKIPPED_ARGS or p.name.startswith("_"):
            continue                      # private (e.g. a cache passed between calls)
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            star = True
            continue
        names.append(p.name)
    return names, star


def _documented(doc, *sections: str) -> set[str]:
    names = set()
    for section in sections:
        for entry in doc[section]:
            for name in entry.name.split(","):
                name = name.strip().lstrip("*").strip()
                if name:
                    names.add(name)
    return names


def _parse(kind, obj):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc's warnings on unknown sections
        if kind is numpydoc.ClassDoc:
            return kind(obj, config={"show_class_members": False})
        return kind(obj)


def _check_function(qualname: str, func) -> list[str]:
    try:
        params, star = _signature_names(func)
    except (TypeError, ValueError):
        return []                         # a builtin without a signature: nothing to check
    target = func.py_func if _is_kernel(func) else func
    try:
        doc = _parse(numpydoc.FunctionDoc, target)
    except Exception as exc:              # a docstring numpydoc cannot parse
        return [f"{qualname}: docstring does not parse ({exc})"]
    documented = _documented(doc, "Parameters", "Other Parameters")
    star_names = {"args", "kwargs"}
    problems = []
    missing = [p for p in params if p not in documented]
    if missing:
        problems.append(f"{qualname}: parameters not documented: {', '.join(missing)}")
    extra = sorted(documented - set(params) - (star_names if star else set()))
    if extra and not star:
        problems.append(f"{qualname}: documents parameters it does not have: {', '.join(extra)}")
    return problems


def _own_constructor(cls) -> bool:
    """Whether the class's constructor is the package's (or a dataclass's) own."""
    if issubclass(cls, enum.Enum):
        return False
    for klass in cls.__mro__:
        if "__init__" in vars(klass) or "__new__" in vars(klass):
            return klass.__module__.startswith("rollerblader") or dataclasses.is_dataclass(klass)
    return False


def _has_fields(cls) -> bool:
    """A dataclass or a NamedTuple: its constructor's arguments are its attributes."""
    return dataclasses.is_dataclass(cls) or (issubclass(cls, tuple) and hasattr(cls, "_fields"))


def _check_class(qualname: str, cls) -> list[str]:
    problems = []
    if _own_constructor(cls):
        try:
            sig = inspect.signature(cls)
        except (TypeError, ValueError):
            sig = None
        if sig is not None:
            params = [p.name for p in sig.parameters.values()
                      if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
                      and p.name not in SKIPPED_ARGS and not p.name.startswith("_")]
            star = any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
                       for p in sig.parameters.values())
            try:
                doc = _parse(numpydoc.ClassDoc, cls)
            except Exception as exc:
                return [f"{qualname}: docstring does not parse ({exc})"]
            given = _documented(doc, "Parameters", "Other Parameters")
            documented = given | (_documented(doc, "Attributes")
                                  if _has_fields(cls) else set())
            missing = [p for p in params if p not in documented]
            if missing:
                problems.append(f"{qualname}: constructor parameters not documented: "
                                f"{', '.join(missing)}")
            extra = sorted(given - set(params))
            if extra and not star:
                problems.append(f"{qualname}: documents parameters it does not have: "
                                f"{', '.join(extra)}")
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(member, (staticmethod, classmethod)):
            member = member.__func__
        if inspect.isfunction(member) or _is_kernel(member):
            problems += _check_function(f"{qualname}.{name}", member)
    return problems


def public_objects() -> dict[str, object]:
    """qualified name -> object, for every public function and class of the package."""
    found: dict[str, object] = {}
    seen: set[int] = set()
    for modname in public_modules():
        module = importlib.import_module(modname)
        names = set(getattr(module, "__all__", []))
        for name, obj in vars(module).items():
            if (not name.startswith("_") and getattr(obj, "__module__", None) == modname
                    and (inspect.isfunction(obj) or inspect.isclass(obj) or _is_kernel(obj))):
                names.add(name)
        for name in sorted(names):
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj) or _is_kernel(obj)):
                continue                  # constants
            if id(obj) in seen:
                continue                  # re-exported: checked where it is defined
            seen.add(id(obj))
            found[f"{getattr(obj, '__module__', modname)}.{obj.__qualname__}"] = obj
    return found


def offenders() -> list[str]:
    problems = []
    for qualname, obj in sorted(public_objects().items()):
        if inspect.isclass(obj):
            problems += _check_class(qualname, obj)
        else:
            problems += _check_function(qualname, obj)
    return problems


def test_the_walk_covers_the_package():
    objects = public_objects()
    assert len(public_modules()) > 40
    for name in ("rollerblader.simulation.simulate.simulate", "rollerblader.model.robot.Robot",
                 "rollerblader.model.kernels.shape_eval",
                 "rollerblader.hardware.servo_model.follow"):
        assert name in objects, name
    assert not any("._generated." in n or "._io." in n for n in objects)


def test_every_public_parameter_is_documented():
    problems = offenders()
    assert not problems, (f"{len(problems)} docstrings do not match their signatures:\n"
                          + "\n".join(problems))


# --- the checker itself, on small examples ----------------------------------------------

def _documented_ok(a, b=1):
    """Add.

    Parameters
    ----------
    a, b : float
        Terms [m].
    """


def _documented_missing(a, b):
    """Add.

    Parameters
    ----------
    a : float
        A term [m].
    """


def _documented_extra(a):
    """Add.

    Parameters
    ----------
    a : float
        A term [m].
    c : float
        Not a parameter.
    """


def _documented_star(a, **kwargs):
    """Forward.

    Parameters
    ----------
    a : float
        A term [m].
    **kwargs
        Passed on.
    """


@dataclasses.dataclass(frozen=True)
class _Fields:
    """A dataclass.

    Parameters
    ----------
    x : float
        Position [m].

    Attributes
    ----------
    y : float
        Speed [m/s].
    """

    x: float
    y: float
    z: float = 0.0


@pytest.mark.parametrize("func, expected", [
    (_documented_ok, []),
    (_documented_missing, ["not documented: b"]),
    (_documented_extra, ["does not have: c"]),
    (_documented_star, []),
])
def test_the_checker_on_functions(func, expected):
    problems = _check_function(func.__name__, func)
    assert len(problems) == len(expected)
    for problem, text in zip(problems, expected, strict=True):
        assert text in problem


def test_the_checker_on_a_dataclass():
    assert _check_class("_Fields", _Fields) == ["_Fields: constructor parameters not "
                                                "documented: z"]


def test_the_checker_on_a_numba_kernel():
    numba = pytest.importorskip("numba")
    kernel = numba.njit(_documented_missing)
    assert _check_function("k", kernel) == ["k: parameters not documented: b"]
