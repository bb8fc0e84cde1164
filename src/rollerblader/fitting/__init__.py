"""Fit the plant's parameters (servo lag, leg gains, masses, ...) to a tracked experiment.

::

    from rollerblader.fitting import fit
    res = fit("run.csv", "asymmetric", params=("lag", "leg_gain"))
    print(res.report())            # values, uncertainties, what the data cannot determine
    res.write_toml("fitted.toml")  # [robot] and [servos]: simulate --robot/--servo-model

See ``docs/fitting.md``.
"""

from .fit import FitResult, fit
from .parameters import PARAMETERS, FitParameter, Plant, get_parameters
from .plots import fit_figure

__all__ = ["PARAMETERS", "FitParameter", "FitResult", "Plant", "fit", "fit_figure",
           "get_parameters"]
