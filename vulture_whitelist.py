"""Names vulture cannot see used: read by `python -m vulture src/rollerblader
vulture_whitelist.py --min-confidence 60` (tests/test_dead_code.py), never imported.

Only false positives belong here: a name called by a framework, public API that the docs
document and the tests use but no module of the package calls, or an attribute set for a
library to read. Each entry says which. Real dead code is deleted instead.
"""

from types import SimpleNamespace

_ = SimpleNamespace()

_whitelist = [
    # --- called by Python or by a library, not by us
    _.__getattr__,          # __init__.py, dynamics/__init__.py: PEP 562 lazy exports
    _.__dir__,              # __init__.py, dynamics/__init__.py: PEP 562, lists the lazy names
    _.draw_idle,            # analysis/animation.py: overrides matplotlib's canvas method
    _._print_Symbol,        # model/codegen.py: SymPy's printer dispatches on the class name
    _.auto_restart,         # sweep/engine.py: read by dask's Nanny (no restart of a worker)
    _.roi,                  # tracking/render.py: a view of the canvas, updated in place
    _.bytes_written,        # hardware/minissc.py: the link's byte count, read by callers/tests
    _.on_start,             # _numba_cache.py: numba.core.event.Listener hook (compile timer)
    _.on_end,               # _numba_cache.py: numba.core.event.Listener hook (compile timer)

    # --- public API: documented in docs/ and exercised by tests/ or examples/
    _.momentum_coefficients,  # dynamics/connection.py: ReducedDynamics, docs/tutorial.md §9
    _.reconstruct,            # dynamics/connection.py: ReducedDynamics, docs/tutorial.md §9
    _.SEGMENT_COLUMNS,        # gaits/path.py: names the segment table's columns (kernels.py)
    _.rddot,                  # gaits/path.py: ShapeSample field (r'' of the shape)
    _.always,                 # gaits/path.py: ContactSchedule, no blade ever switches
    _.duty_factor,            # gaits/stroke.py: StrokeLeg, docs/gaits.md
    _.angle_resolution,       # hardware/calibration.py: Calibration, one count in rad
    _.to_toml,                # hardware/calibration.py: Calibration writer
    _.default_calibration_file,  # hardware/calibration.py: the shipped data/calibration.toml
    _.wait_for,               # hardware/emulator.py: Emulator, wait for N bytes (docs/hardware.md §6)
    _.wait_disconnect,        # hardware/emulator.py: Emulator, wait for the port to close
    _.disconnect,             # hardware/emulator.py: Emulator, drop the link (a cable pulled)
    _.read_records,           # hardware/emulator.py: the emulator's CSV back (docs/hardware.md)
    _.received_counts,        # hardware/emulator.py: frames rebuilt (examples/servo_dry_run.py)
    _.reach_range,            # hardware/legs.py: LegGeometry, reach limits at a blade height
    _.joint_rates_from_servo,  # hardware/legs.py: LegGeometry, the belt coupling
    _.servo_angles,           # hardware/legs.py: LegGeometry, pose -> servo angles
    _.blade_pose,             # hardware/legs.py: LegGeometry, servo angles -> pose
    _.completed,              # hardware/streamer.py: StreamResult, every frame was sent
    _.tick,                   # hardware/streamer.py: VirtualClock, advance the time
    _.to_pandas,              # simulation/result.py, batch.py: docs/results.md, docs/tutorial.md
    _.cycle_states,           # simulation/result.py: SimResult, docs/tutorial.md §5
    _.sample_stride,          # simulation/result.py: SimResult field, docs/results.md
    _.linear_problem,         # simulation/rhs.py: the integrator's textbook ODE (test_dop853)
    _.from_trajectory,        # tracking/experiment.py: Experiment from a simulated Trajectory
    _.profiles,               # tracking/marker.py: MarkerFit field, fraction of edge profiles
    _.displacement,           # synthesis/cycle_map.py: CycleMap field, the cycle's motion
]
