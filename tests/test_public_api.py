"""The package's public surface: what each package exports, that the exports resolve to
the objects that define them, that ``import rollerblader`` stays light, and that every
public name is documented."""

import importlib
import inspect
import subprocess
import sys

import numpy as np
import pytest

MODULES = ["rollerblader", "rollerblader.simulation", "rollerblader.gaits",
           "rollerblader.model", "rollerblader.tracking", "rollerblader.hardware",
           "rollerblader.dynamics", "rollerblader.sweep", "rollerblader.studio",
           "rollerblader.geometry", "rollerblader.synthesis", "rollerblader.control",
           "rollerblader.fitting"]

# name -> module that defines it (the exports the issue asks for, checked by identity)
EXPECTED = {
    "rollerblader": {
        "simulate": "rollerblader.simulation.simulate",
        "simulate_many": "rollerblader.simulation.batch",
        "SimResult": "rollerblader.simulation.result",
        "SolverOptions": "rollerblader.simulation.simulate",
        "BatchResult": "rollerblader.simulation.batch",
        "Robot": "rollerblader.model.robot",
        "Gait": "rollerblader.gaits.gait",
        "Trajectory": "rollerblader.trajectory",
    },
    "rollerblader.dynamics": {
        "ReducedDynamics": "rollerblader.dynamics.connection",
    },
    "rollerblader.hardware": {
        "ServoDynamics": "rollerblader.hardware.servo_model",
        "ServoResponse": "rollerblader.hardware.servo_model",
        "FollowedLeg": "rollerblader.hardware.servo_model",
        "follow": "rollerblader.hardware.servo_model",
        "Spring": "rollerblader.hardware.loads",
        "LoadSeries": "rollerblader.hardware.loads",
        "LoadReport": "rollerblader.hardware.loads",
        "TorqueRating": "rollerblader.hardware.loads",
        "HS805BB_TORQUE": "rollerblader.hardware.loads",
        "gait_loads": "rollerblader.hardware.loads",
        "best_spring": "rollerblader.hardware.loads",
        "joint_torques": "rollerblader.hardware.loads",
    },
}


@pytest.mark.parametrize("package", sorted(EXPECTED))
def test_package_exports_the_defining_objects(package):
    pkg = importlib.import_module(package)
    for name, defining in EXPECTED[package].items():
        assert name in pkg.__all__, f"{package}.__all__ lacks {name!r}"
        assert name in dir(pkg), f"dir({package}) lacks {name!r}"
        source = importlib.import_module(defining)
        assert getattr(pkg, name) is getattr(source, name), f"{package}.{name}"


@pytest.mark.parametrize("package", MODULES)
def test_every_name_in_all_resolves(package):
    pkg = importlib.import_module(package)
    assert len(set(pkg.__all__)) == len(pkg.__all__), f"{package}.__all__ repeats a name"
    missing = [name for name in pkg.__all__ if not hasattr(pkg, name)]
    assert not missing, f"{package}.__all__ names what it does not have: {missing}"


def test_unknown_attribute_is_an_attribute_error():
    import rollerblader
    import rollerblader.dynamics

    with pytest.raises(AttributeError, match="simulat"):
        rollerblader.simulat  # noqa: B018 (a typo of simulate)
    with pytest.raises(AttributeError, match="Reduced"):
        rollerblader.dynamics.Reduced  # noqa: B018
    assert not hasattr(rollerblader, "SimRes")


def _imported_after(statement: str) -> set[str]:
    """Top-level modules imported by a fresh interpreter that runs ``statement``."""
    code = (f"import sys\n{statement}\n"
            "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    return set(out.stdout.split())


@pytest.mark.parametrize("statement", ["import rollerblader",
                                       "import rollerblader.dynamics",
                                       "import rollerblader.hardware",
                                       "from rollerblader import Robot, get_gait"])
def test_import_does_not_load_the_simulator(statement):
    loaded = _imported_after(statement)
    assert "rollerblader" in loaded
    heavy = loaded & {"numba", "scipy", "sympy", "matplotlib", "pandas"}
    assert not heavy, f"{statement!r} imported {sorted(heavy)}"


def test_first_use_of_a_lazy_name_loads_the_simulator():
    # the check above is not vacuous: the same probe sees numba once simulate is touched
    loaded = _imported_after("import rollerblader\nrollerblader.simulate")
    assert {"numba", "scipy"} <= loaded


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


def test_simresult_to_pandas_holds_the_csv(tmp_path):
    # the DataFrame is the CSV's table: same columns, indexed by t, the same numbers (to the
    # CSV's 12 significant digits), read back here by pandas itself
    pd = pytest.importorskip("pandas")
    import rollerblader

    res = rollerblader.simulate(rollerblader.Robot(), rollerblader.get_gait("gait2"), cycles=1)
    df = res.to_pandas()
    res.to_csv(tmp_path / "run.csv")
    csv = pd.read_csv(tmp_path / "run.csv", comment="#").set_index("t")
    assert df.index.name == "t" and list(df.columns) == list(csv.columns)
    assert {"x", "y", "theta", "gamma1", "d2", "xdot"} <= set(df.columns)
    assert len(df) == len(res.t) and len(df) > 10
    np.testing.assert_allclose(df.index.to_numpy(), res.t, rtol=0, atol=0)
    np.testing.assert_allclose(df[["x", "y", "theta"]].to_numpy(), res.q[:, :3], rtol=0, atol=0)
    for name in csv.columns:
        a = df[name].to_numpy(dtype=float)
        b = csv[name].to_numpy(dtype=float)
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12, equal_nan=True,
                                   err_msg=name)
