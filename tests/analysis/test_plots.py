"""Figures and animations of a run: what they draw, and the files they write."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from PIL import Image

from rollerblader import ParameterError, Robot, RollerbladerError, get_gait
from rollerblader.analysis.animation import animate_result, frame_times
from rollerblader.analysis.plots import (
    GID_OUTLINE,
    GID_TOUCHDOWN,
    plot_gait_diagram,
    plot_result,
    save_figure,
)
from rollerblader.simulation import simulate

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# the library's Type I gait1: PUSH 1/4, COAST 1/2, RETURN 1/4, legs half a cycle apart,
# so each blade lifts and touches down once a cycle
STROKE = get_gait("gait1")


@pytest.fixture(scope="module")
def sym():
    return simulate(Robot(), get_gait("symmetric"), cycles=1)


@pytest.fixture(scope="module")
def stroke():
    return simulate(Robot(), STROKE, cycles=1)


def _axes(fig: Figure) -> dict:
    return {ax.get_label(): ax for ax in fig.axes}


def _gid_artists(ax, gid: str) -> list:
    return [a for a in ax.get_children() if a.get_gid() == gid]


# -- plot_result ---------------------------------------------------------------------------
def test_overview_has_its_panels_with_units(sym):
    fig = plot_result(sym)
    axes = _axes(fig)
    for label in ("path", "theta", "velocity", "velocity-angular", "energy"):
        assert label in axes
    assert axes["path"].get_aspect() == 1.0
    assert axes["path"].get_xlabel() == "x [m]" and axes["path"].get_ylabel() == "y [m]"
    assert "[rad]" in axes["theta"].get_ylabel()
    assert "[m/s]" in axes["velocity"].get_ylabel()
    assert "[rad/s]" in axes["velocity-angular"].get_ylabel()
    assert "[J]" in axes["energy"].get_ylabel()
    assert axes["energy"].get_xlabel() == "t [s]"
    assert axes["path"].get_legend() is not None
    assert axes["velocity"].get_legend() is not None
    assert "symmetric" in fig.get_suptitle()


@pytest.mark.parametrize("every, expected", [(0.25, 5), (0.5, 3), (1.0, 2), (0.3, 5)])
def test_robot_drawn_at_regular_intervals(sym, every, expected):
    fig = plot_result(sym, robot_every=every)
    assert len(_gid_artists(_axes(fig)["path"], GID_OUTLINE)) == expected


def test_default_outlines_are_a_few_per_cycle():
    res = simulate(Robot(), get_gait("symmetric"), cycles=3)
    n = len(_gid_artists(_axes(plot_result(res))["path"], GID_OUTLINE))
    assert 4 <= n <= 10  # not one, not cluttered


def test_start_and_end_are_marked(sym):
    ax = _axes(plot_result(sym))["path"]
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert "start" in labels and "end" in labels


def test_no_touchdown_markers_without_touchdowns(sym):
    ax = _axes(plot_result(sym))["energy"]
    assert _gid_artists(ax, GID_TOUCHDOWN) == []


def test_touchdown_markers_match_events(stroke):
    touch = [e for e in stroke.events if e.kind == "touchdown"]
    assert touch, "the test gait should touch down within a cycle"
    ax = _axes(plot_result(stroke))["energy"]
    markers = _gid_artists(ax, GID_TOUCHDOWN)
    assert len(markers) == len(touch)
    assert sorted(float(m.get_xdata()[0]) for m in markers) == pytest.approx(
        [e.t for e in touch])
    notes = [t.get_text() for t in ax.texts]
    assert sum(" J" in s and "blade" in s for s in notes) == len(touch)


def test_lifted_blades_are_drawn_hollow(stroke):
    ax = _axes(plot_result(stroke, robot_every=0.1))["path"]
    blades = [p for p in ax.patches
              if isinstance(p, Polygon) and p.get_gid() != GID_OUTLINE and len(p.get_xy()) == 5]
    hollow = [p for p in blades if not p.get_fill()]
    solid = [p for p in blades if p.get_fill()]
    assert hollow and solid
    k = np.searchsorted(stroke.t, 0.3)  # blade 2 is lifted from 0.25 s to 0.5 s
    assert not stroke.contacts[k, 1]


def test_gait1_touchdowns_are_marked():
    res = simulate(Robot(), get_gait("gait1"), cycles=2)
    touch = [e for e in res.events if e.kind == "touchdown"]
    assert touch
    ax = _axes(plot_result(res))["energy"]
    assert len(_gid_artists(ax, GID_TOUCHDOWN)) == len(touch)
    timing = _axes(plot_gait_diagram(res))["timing"]
    assert timing.collections  # bars drawn, with or without phase labels


@pytest.mark.parametrize("ext, magic", [(".png", PNG_MAGIC), (".svg", None), (".pdf", b"%PDF")])
def test_overview_saved_by_extension(sym, tmp_path, ext, magic):
    path = tmp_path / f"overview{ext}"
    fig = plot_result(sym, path, dpi=40)
    assert isinstance(fig, Figure)
    data = path.read_bytes()
    if magic is not None:
        assert data.startswith(magic)
    else:
        assert b"<svg" in data[:2000]
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left


def test_png_is_a_valid_image_of_the_figure(sym, tmp_path):
    path = tmp_path / "overview.PNG"
    fig = plot_result(sym, path, dpi=30, figsize=(10.0, 6.0))
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size == (300, 180)                    # figsize [in] x dpi
        px = np.asarray(im.convert("L"), dtype=float)
    # not blank: a white page with the drawing on it (the path, curves, text)
    assert px.max() - px.min() > 150
    dark = np.mean(px < 128)
    assert 0.01 < dark < 0.5
    # the figure returned is the one written: its titles and labels are set
    assert "symmetric" in fig.get_suptitle()
    axes = _axes(fig)
    assert axes["path"].get_xlabel() == "x [m]" and axes["energy"].get_xlabel() == "t [s]"
    assert all(ax.get_ylabel() for name, ax in axes.items() if name != "<colorbar>")


def test_save_figure_is_one_writer_for_every_figure(sym, tmp_path):
    from rollerblader.hardware import plots as hardware_plots
    from rollerblader.tracking import plots as tracking_plots

    assert hardware_plots.save_figure is save_figure
    assert tracking_plots.save_figure is save_figure
    out = save_figure(plot_gait_diagram(sym), tmp_path / "g.png", dpi=20)
    assert out == tmp_path / "g.png"
    with Image.open(out) as im:
        assert im.size == (240, 104)                    # (12 x 5.2 in) x 20 dpi


def test_simresult_plot_method(sym, tmp_path):
    fig = sym.plot(tmp_path / "o.png", dpi=30, title="my title")
    assert fig.get_suptitle() == "my title"
    assert (tmp_path / "o.png").read_bytes().startswith(PNG_MAGIC)


@pytest.mark.parametrize("name", ["overview.jpg", "overview", "overview.gif"])
def test_bad_figure_extension_writes_nothing(sym, tmp_path, name):
    with pytest.raises(ParameterError) as err:
        plot_result(sym, tmp_path / name)
    assert ".png" in str(err.value)
    assert list(tmp_path.iterdir()) == []


def test_failed_save_leaves_nothing(sym, tmp_path, monkeypatch):
    def boom(self, *args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(Figure, "savefig", boom)
    with pytest.raises(OSError):
        plot_result(sym, tmp_path / "o.png")
    assert list(tmp_path.iterdir()) == []


def test_bad_robot_every(sym):
    with pytest.raises(ParameterError):
        plot_result(sym, robot_every=0.0)


def test_pyplot_state_untouched(sym):
    import matplotlib.pyplot as plt

    plt.close("all")
    plot_result(sym)
    plot_gait_diagram(sym)
    assert plt.get_fignums() == []                      # no figure registered with pyplot


# -- plot_gait_diagram -----------------------------------------------------------------
def test_gait_diagram_of_a_gait(tmp_path):
    path = tmp_path / "gait.png"
    fig = plot_gait_diagram(get_gait("asymmetric"), path, cycles=1, dpi=30)
    axes = _axes(fig)
    assert {"timing", "blade-paths"} <= set(axes)
    assert axes["blade-paths"].get_aspect() == 1.0
    assert "[m]" in axes["blade-paths"].get_xlabel()
    assert "[s]" in axes["timing"].get_xlabel()
    texts = [t.get_text() for t in axes["timing"].texts]
    assert texts.count("down") == 2  # one bar per leg: Type II blades never lift
    assert path.read_bytes().startswith(PNG_MAGIC)


def test_gait_diagram_labels_phases(stroke):
    fig = plot_gait_diagram(stroke, cycles=2)
    axes = _axes(fig)
    texts = [t.get_text() for t in axes["timing"].texts]
    for kind in ("PUSH", "COAST", "RETURN"):
        assert kind in texts
    # blade paths: solid while down, dashed while lifted
    styles = {ln.get_linestyle() for ln in axes["blade-paths"].get_lines()}
    assert "-" in styles and "--" in styles


def test_gait_diagram_bars_follow_the_schedule(stroke):
    ax = _axes(plot_gait_diagram(STROKE, cycles=1))["timing"]
    # the thin schedule strips under the phases: each leg down 0.75 of the cycle
    strips = [c for c in ax.collections
              if np.allclose(c.get_paths()[0].get_extents().height, 0.06)]
    total = sum(p.get_extents().width for c in strips for p in c.get_paths())
    assert total == pytest.approx(1.5)


def test_gait_diagram_bad_extension(tmp_path):
    with pytest.raises(ParameterError):
        plot_gait_diagram(STROKE, tmp_path / "g.bmp")
    assert list(tmp_path.iterdir()) == []


# -- animation ---------------------------------------------------------------------------
def test_frame_times():
    t = frame_times(0.0, 1.0, fps=10, speed=2.0)
    assert t == pytest.approx(np.linspace(0.0, 1.0, 6))
    t = frame_times(0.0, 1.0, fps=4)
    assert t[0] == 0.0 and t[-1] == 1.0 and len(t) == 5
    assert frame_times(0.0, 0.95, fps=2)[-1] == pytest.approx(0.95)


def test_animate_gif(stroke, tmp_path, capsys):
    path = tmp_path / "run.gif"
    animate_result(stroke, path, fps=5, dpi=30)
    assert path.read_bytes()[:6] == b"GIF89a"
    with Image.open(path) as im:
        assert im.n_frames == len(frame_times(0.0, float(stroke.t[-1]), 5))
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]
    assert "frame" not in capsys.readouterr().err  # few frames: no progress bar


def test_animate_speed_changes_frame_count(sym, tmp_path):
    path = tmp_path / "fast.gif"
    sym.animate(path, fps=6, speed=2.0, dpi=25, trail=False)
    with Image.open(path) as im:
        assert im.n_frames == 4  # 0, 1/3, 2/3, 1 s


def test_animate_progress_bar(sym, tmp_path, capsys):
    animate_result(sym, tmp_path / "p.gif", fps=4, dpi=20, progress=True)
    assert "frame" in capsys.readouterr().err


def test_progress_bar_shown_by_default_for_long_animations(sym, tmp_path, capsys,
                                                            monkeypatch):
    import rollerblader.analysis.animation as anim

    monkeypatch.setattr(anim, "PROGRESS_THRESHOLD", 3)  # stands in for ~100 frames
    anim.animate_result(sym, tmp_path / "p.gif", fps=4, dpi=20)
    err = capsys.readouterr().err
    assert "/5 [" in err and "frame" in err  # a bar over the 5 frames (refresh is timed)


def test_animate_mp4(stroke, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    path = tmp_path / "run.mp4"
    animate_result(stroke, path, fps=5, dpi=30)
    assert path.read_bytes()[4:8] == b"ftyp"
    assert [p.name for p in tmp_path.iterdir()] == ["run.mp4"]


def test_mp4_without_imageio_ffmpeg(stroke, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    with pytest.raises(RollerbladerError) as err:
        animate_result(stroke, tmp_path / "run.mp4", fps=5, dpi=30)
    assert "imageio-ffmpeg" in str(err.value) and ".gif" in str(err.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["run.avi", "run.png", "run"])
def test_animate_bad_extension(stroke, tmp_path, name):
    with pytest.raises(ParameterError) as err:
        animate_result(stroke, tmp_path / name)
    assert err.value.field == "animate"
    assert err.value.allowed == "a .gif or .mp4 path"
    assert list(tmp_path.iterdir()) == []


def test_animate_failure_leaves_nothing(stroke, tmp_path, monkeypatch):
    from matplotlib.animation import PillowWriter

    grab = PillowWriter.grab_frame
    calls = []

    def fail_on_third(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("writer failed")
        return grab(self, *args, **kwargs)

    monkeypatch.setattr(PillowWriter, "grab_frame", fail_on_third)
    with pytest.raises(RuntimeError):
        animate_result(stroke, tmp_path / "run.gif", fps=5, dpi=20)
    assert list(tmp_path.iterdir()) == []


def test_new_figure_is_sized_has_its_own_agg_canvas_and_leaves_pyplot_alone(tmp_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from rollerblader.analysis.plots import new_figure, save_figure

    before = set(sys.modules.get("matplotlib.pyplot").get_fignums()) \
        if "matplotlib.pyplot" in sys.modules else set()
    fig = new_figure((4.0, 3.0))
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert tuple(fig.get_size_inches()) == (4.0, 3.0)
    assert fig.get_layout_engine() is not None
    fig.add_subplot().plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "f.png", dpi=50)
    assert Image.open(path).size == (200, 150)
    if "matplotlib.pyplot" in sys.modules:
        assert set(sys.modules["matplotlib.pyplot"].get_fignums()) == before
