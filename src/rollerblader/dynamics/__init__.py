"""The equations of motion of each contact mode, evaluated from the generated kernels.

Modules: :mod:`.common` (mass matrix, constraints, momenta), :mod:`.reduced` (the
Lagrangian reduction: connection and momentum equation), :mod:`.full` (Lagrange--d'Alembert
with multipliers), :mod:`.transitions` (touchdown and liftoff), :mod:`.connection`
(:class:`ReducedDynamics`, the reduced equations as an object).

:class:`ReducedDynamics` is imported on first use, so that importing this package does not
compile the kernels.
"""

from importlib import import_module

__all__ = ["ReducedDynamics"]

_LAZY = {"ReducedDynamics": "rollerblader.dynamics.connection"}


def __getattr__(name: str):
    """Import :class:`ReducedDynamics` on first use (PEP 562)."""
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(
            f"module 'rollerblader.dynamics' has no attribute {name!r}") from None
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The package's names, the lazy ones included."""
    return sorted(set(globals()) | set(_LAZY))
