"""rollerblader: model, simulate, drive and track the ROLLERBLADER robot.

Chitta, Heger and Kumar, "Design and Gait Control of a Rollerblading Robot", ICRA 2004.

The public names other than the errors are imported from their modules on first use
(:func:`simulate`, :func:`simulate_many`, :class:`SimResult`, :class:`SolverOptions`,
:class:`BatchResult` from :mod:`rollerblader.simulation`; :class:`Gait`,
:func:`get_gait`, :func:`load_gait` from :mod:`rollerblader.gaits`; :class:`Robot`,
:class:`Trajectory`), so that ``import rollerblader``, and with it ``rollerblader
--version`` and ``--help``, stays fast (the simulator loads SciPy and the compiled Numba
kernels; the gaits NumPy and Matplotlib).
"""

from importlib import import_module

from ._validation import ParameterError, RollerbladerError

__version__ = "0.1.0"

# name -> module that defines it, imported when the name is first looked up
_LAZY = {
    "Gait": "rollerblader.gaits",
    "get_gait": "rollerblader.gaits",
    "load_gait": "rollerblader.gaits",
    "Robot": "rollerblader.model",
    "Trajectory": "rollerblader.trajectory",
    "BatchResult": "rollerblader.simulation",
    "SimResult": "rollerblader.simulation",
    "SolverOptions": "rollerblader.simulation",
    "simulate": "rollerblader.simulation",
    "simulate_many": "rollerblader.simulation",
}

__all__ = ["BatchResult", "Gait", "ParameterError", "Robot", "RollerbladerError",
           "SimResult", "SolverOptions", "Trajectory", "get_gait", "load_gait", "simulate",
           "simulate_many", "__version__"]


def __getattr__(name: str):
    """Import a public name on first use (PEP 562)."""
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'rollerblader' has no attribute {name!r}") from None
    value = getattr(import_module(module), name)
    globals()[name] = value        # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    """The module's names, the lazy ones included."""
    return sorted(set(globals()) | set(_LAZY))
