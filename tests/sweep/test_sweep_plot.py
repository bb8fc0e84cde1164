"""sweep-plot: a heat map over a grid with failed cells hatched, points for a sample, a
line for one parameter; PNGs of the asked size that are not blank; clear errors."""

import math

import numpy as np
import pytest
from matplotlib.image import imread
from sweep_helpers import cli

from rollerblader import RollerbladerError
from rollerblader.cli.main import main
from rollerblader.sweep.engine import EngineOptions
from rollerblader.sweep.plot import GID_FAILED, plot_sweep
from rollerblader.sweep.run import run_sweep
from rollerblader.sweep.spec import parse_spec

SYM_PHASE = 1.5 * math.pi


@pytest.fixture(scope="module")
def grid_dir(dask_client, tmp_path_factory):
    """symmetric gait, 3 x 3 grid; right.d.phase = 0 is incompatible at t = 0 (failed)."""
    out = tmp_path_factory.mktemp("plot") / "grid"
    spec = parse_spec({"gait": "symmetric", "cycles": 2,
                       "grid": {"right.d.phase": [0.0, SYM_PHASE, SYM_PHASE + 1e-9],
                                "robot.M": [2.0, 3.0, 4.0]}})
    run_sweep(spec, out, options=EngineOptions(client=dask_client))
    return out


def failed_artists(fig):
    return [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == GID_FAILED]


def assert_png(path, size):
    img = imread(path)
    assert img.shape[1] == size[0] and img.shape[0] == size[1]
    colours = np.unique((img[..., :3] * 255).astype(int).reshape(-1, 3), axis=0)
    assert len(colours) > 50                                  # not blank


def test_a_grid_heat_map_hatches_its_failed_cells(grid_dir, tmp_path):
    import pandas as pd

    df = pd.read_parquet(grid_dir)
    n_failed = int((df["status"] == "failed").sum())
    assert n_failed == 3                                      # the phase-0 column
    fig = plot_sweep(grid_dir, tmp_path / "map.png", x="robot.M", y="right.d.phase",
                     color="settled_dx", size=(640, 480))
    assert_png(tmp_path / "map.png", (640, 480))
    assert len(failed_artists(fig)) == n_failed
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert "settled_dx [m]" in labels                         # the colour bar, with unit
    assert fig.axes[0].get_xlabel() == "robot.M [kg]"
    assert fig.axes[0].get_ylabel() == "right.d.phase [rad]"


def test_a_line_plot_marks_failed_runs(grid_dir, tmp_path):
    fig = plot_sweep(grid_dir, tmp_path / "line.png", x="right.d.phase", y="robot.M",
                     line=True, size=(500, 400))
    assert_png(tmp_path / "line.png", (500, 400))
    assert len(failed_artists(fig)) == 1                      # one marker set
    assert len(failed_artists(fig)[0].get_xdata()) == 3
    # one parameter of the grid held at a value (the nearest grid value: 0.0, failed)
    fig = plot_sweep(grid_dir, tmp_path / "at.png", x="robot.M", at={"right.d.phase": 0.2})
    assert "right.d.phase = 0" in fig.axes[0].get_title()
    assert list(failed_artists(fig)[0].get_xdata()) == [2.0, 3.0, 4.0]


def test_a_sample_is_drawn_as_points_and_one_parameter_as_a_line(dask_client, tmp_path):
    spec = parse_spec({"gait": "asymmetric", "cycles": 1,
                       "sample": {"n": 12, "seed": 5, "left.gamma.amplitude": [0.1, 0.3],
                                  "robot.M": [2.0, 5.0]}})
    run_sweep(spec, tmp_path / "s", options=EngineOptions(client=dask_client))
    fig = plot_sweep(tmp_path / "s", tmp_path / "s.png", color="energy_final")
    assert_png(tmp_path / "s.png", (800, 600))
    assert len(fig.axes[0].collections[0].get_offsets()) == 12
    one = parse_spec({"gait": "asymmetric", "cycles": 1,
                      "grid": {"left.gamma.amplitude": [0.1, 0.2, 0.3]}})
    run_sweep(one, tmp_path / "one", options=EngineOptions(client=dask_client))
    fig = plot_sweep(tmp_path / "one", tmp_path / "one.png")
    line = fig.axes[0].get_lines()[0]
    assert list(line.get_xdata()) == [0.1, 0.2, 0.3]
    assert fig.axes[0].get_ylabel() == "dx_per_cycle [m]"


def test_the_cli_writes_the_figure_and_refuses_bad_options_in_one_line(grid_dir, tmp_path,
                                                                      capsys):
    ok = cli("sweep-plot", grid_dir, "--x", "robot.M", "--y", "right.d.phase",
             "--color", "final_x", "--size", "300x200", "--out", tmp_path / "p.png")
    assert ok.returncode == 0, ok.stderr
    assert_png(tmp_path / "p.png", (300, 200))
    for args, match in [
        (["--x", "robot.m"], "--x: got 'robot.m', expected one of the varied parameters"),
        (["--color", "speed"], "--color: got 'speed', expected one of ['final_x'"),
        (["--size", "10x10"], "--size: got '10x10', expected WxH with each of W, H in "
                              "100..4000"),
        (["--x", "robot.M", "--line"], "--at: got 'nothing for right.d.phase', expected PATH=VALUE"),
    ]:
        code = main(["sweep-plot", str(grid_dir), *args, "--out", str(tmp_path / "bad.png")])
        assert code == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and match in lines[0], lines
        assert not (tmp_path / "bad.png").exists()


def test_a_folder_without_a_sweep_is_refused(tmp_path):
    with pytest.raises(RollerbladerError, match="not a sweep folder"):
        plot_sweep(tmp_path, tmp_path / "x.png")
