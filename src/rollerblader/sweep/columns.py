"""The columns of a sweep's rows (one module that the runs and the store both read).

After the varied parameters (one float column each, in spec order) come
:data:`RESULT_COLUMNS`, in order, with their units. The figures are the batch engine's
``SUMMARY_COLUMNS`` (:mod:`rollerblader.simulation.batch`, not imported here so that
planning or reading a sweep does not load the kernels; a test checks that they agree).
"""

# the output columns after the varied parameters, in order, with their units
RESULT_COLUMNS: dict[str, str] = {
    "key": "",
    "status": "",
    "message": "",
    "final_x": "m",
    "final_y": "m",
    "final_theta": "rad",
    "dx_per_cycle": "m",
    "dy_per_cycle": "m",
    "dtheta_per_cycle": "rad",
    "periodic": "",
    "settled_dx": "m",
    "settled_dy": "m",
    "settled_dtheta": "rad",
    "energy_final": "J",
    "max_constraint_residual": "m/s",
    "wall_s": "s",
}
FIGURES = [c for c in RESULT_COLUMNS if c not in ("key", "status", "message", "periodic")]
TRAJECTORY_KEY = "_trajectory"  # where a row carries its trajectory (not a column)
