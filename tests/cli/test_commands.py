"""Start-up and the command set: the compile notice, the cached derivation, command groups
that never vanish, Ctrl-C exits 130, --cycles read alike by simulate and servo."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_helpers import files

import rollerblader
from rollerblader import _numba_cache
from rollerblader._numba_cache import _FIRST_COMPILED, COMPILING, KERNEL_MODULES, ensure_consistent
from rollerblader.cli import main as cli_main
from rollerblader.model import equations


# -- first run -----------------------------------------------------------------------------
def test_a_cold_kernel_cache_is_announced_and_a_warm_one_is_not(tmp_path, capsys,
                                                                 monkeypatch):
    timers = []  # the compile timer is started with the notice (not installed here)
    monkeypatch.setattr(_numba_cache._CompileTimer, "install", lambda self: timers.append(self))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = Path(rollerblader.__file__).parent
    for rel in KERNEL_MODULES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(pkg / rel, tmp_path / rel)
    ensure_consistent(tmp_path)
    assert capsys.readouterr().err.strip() == COMPILING and len(timers) == 1
    assert "first run only" in COMPILING and " s" not in COMPILING  # no promised duration
    for rel in _FIRST_COMPILED:  # what Numba leaves once it has compiled them
        src = tmp_path / rel
        (src.parent / "__pycache__" / f"{src.stem}.body_terms-11.py311.nbi").write_bytes(b"x")
    ensure_consistent(tmp_path)
    assert capsys.readouterr().err == "" and len(timers) == 1


def test_the_compile_time_is_measured_and_said_once_the_compilations_stop(capsys,
                                                                          monkeypatch):
    """After the notice, the time the compilations took (Numba's own compile events) is
    said once they have stopped for QUIET seconds: measured, not promised."""
    import numba
    from numba.core import event

    monkeypatch.setattr(_numba_cache, "QUIET", 0.2)
    # a timer the session's own first compilation started (a cold cache, as in CI) hears
    # this test's compilation too: it stays quiet here
    for old in list(_numba_cache._timers):
        monkeypatch.setattr(old, "_done", True)
    monkeypatch.setattr(_numba_cache, "REPORT", True)  # as the command line sets it
    monkeypatch.setattr(_numba_cache, "_timers", [])
    timer = _numba_cache._CompileTimer()
    timer.install()
    try:
        @numba.njit(cache=False)
        def _twice(x):
            return 2 * x

        assert _twice(21) == 42  # compiled now: one compile event, nested ones inside
        deadline = time.monotonic() + 60
        while not timer._done and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        if not timer._done:
            event.unregister("numba:compile", timer._listener)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("compiled the numerical kernels in "), err
    assert 0.0 < timer.compiling <= timer.last_end - timer.t0
    assert timer._listener not in event._registered["numba:compile"]  # it stopped listening
    _numba_cache.report_compile_time()  # said once only
    assert capsys.readouterr().err == ""


def test_a_program_or_test_session_gets_the_notice_only(capsys, monkeypatch):
    """Without the command line's REPORT, a compilation is not reported (a line arriving
    later from a timer would land in whatever the program prints then)."""
    monkeypatch.setattr(_numba_cache, "REPORT", False)
    timer = _numba_cache._CompileTimer()
    timer.start()
    timer.end()
    timer._timer.cancel()
    timer.report()
    assert not timer._done and capsys.readouterr().err == ""


def test_equations_are_derived_once_then_read_from_the_cache(tmp_path, monkeypatch, capsys):
    # mode "right": the derivation the other equations test needs too (SymPy's work is
    # also memoised in the process, so the suite derives it once)
    monkeypatch.setenv("ROLLERBLADER_CACHE_DIR", str(tmp_path))
    assert not equations.is_cached("right")
    assert cli_main.main(["equations", "--mode", "right"]) == 0
    first = capsys.readouterr()
    assert "deriving the equations" in first.err
    cached = list(tmp_path.iterdir())
    assert [p.name for p in cached] == [f"equations-{equations.derivation_key()}-right.txt"]
    assert cached[0].read_text() + "\n" == first.out
    assert equations.is_cached("right")
    assert cli_main.main(["equations", "--mode", "right"]) == 0
    second = capsys.readouterr()
    assert second.out == first.out and second.err == ""


def test_the_cache_key_changes_with_any_deriving_source(tmp_path):
    copies = []
    for src in equations.DERIVING_SOURCES:
        shutil.copy(src, tmp_path / src.name)
        copies.append(tmp_path / src.name)
    key = equations.derivation_key(tuple(copies))
    assert key == equations.derivation_key()
    copies[0].write_text(copies[0].read_text() + "\n# an edit\n")
    assert equations.derivation_key(tuple(copies)) != key


def test_a_bad_mode_is_a_parameter_error():
    with pytest.raises(rollerblader.ParameterError, match=r"mode: got 'sideways', expected "
                                                          r"one of both, left, right, none"):
        equations.render("sideways")


# -- command groups never vanish ---------------------------------------------------------
def test_a_broken_module_of_the_package_is_an_error_not_a_missing_command(tmp_path,
                                                                         monkeypatch):
    (tmp_path / "broken_cmds.py").write_text("from rollerblader import no_such_name\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(cli_main.COMMAND_MODULES, "broken_cmds", (("broken",), "tracking"))
    with pytest.raises(ImportError, match="no_such_name"):
        cli_main.build_parser()
    monkeypatch.delitem(cli_main.COMMAND_MODULES, "broken_cmds")
    monkeypatch.setitem(cli_main.COMMAND_MODULES, "rollerblader.cli.no_such_module",
                        (("nothing",), "tracking"))
    with pytest.raises(ModuleNotFoundError):
        cli_main.build_parser()


def test_a_missing_optional_extra_keeps_its_commands_which_say_what_to_install(
        tmp_path, monkeypatch, capsys):
    (tmp_path / "needs_extra.py").write_text("import no_such_third_party_package_xyz\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(cli_main.COMMAND_MODULES, "needs_extra",
                        (("fancy", "fancier"), "tracking"))
    parser = cli_main.build_parser()
    assert "fancy" in parser.format_help() and "simulate" in parser.format_help()
    assert cli_main.main(["fancier", "--anything", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("rollerblader fancier: error: needs the optional 'tracking' extra (the "
                   "Python package 'no_such_third_party_package_xyz' is not installed): pip "
                   "install 'rollerblader[tracking]'")


# -- Ctrl-C -----------------------------------------------------------------------------
def _start(argv, cwd, wait_for=None):
    proc = subprocess.Popen([sys.executable, "-m", "rollerblader.cli.main", *argv], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MPLBACKEND": "Agg"})
    if wait_for:
        line = proc.stdout.readline()
        assert wait_for in line, line + proc.stderr.read()
    return proc


def test_ctrl_c_stops_the_emulator_with_130_after_writing_what_it_received(tmp_path):
    proc = _start(["servo", "emulate", "--listen", "127.0.0.1:0", "--csv", "rx.csv"],
                  tmp_path, wait_for="listening on")
    try:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "stopped by SIGINT" in err and "wrote rx.csv" in out
    assert (tmp_path / "rx.csv").read_text().startswith("t_s,servo,position")


def test_ctrl_c_stops_a_long_simulation_with_130_and_no_output(tmp_path):
    proc = _start(["simulate", "gait1", "--cycles", "100000", "--out", "long.csv"], tmp_path)
    try:
        time.sleep(3.0)  # past start-up, into the run
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "rollerblader simulate: interrupted"
    assert files(tmp_path) == []


# -- --cycles -------------------------------------------------------------------------------
@pytest.mark.parametrize("text", ["2", "2.0", "2e0"])
def test_servo_and_simulate_read_cycles_alike(cli, text):
    code, out, err = cli("servo", "check", "gait1", "--cycles", text)
    assert code == 0, err
    assert "over 2 cycle(s)" in out
    if text == "2e0":  # simulate reads the same text as the same number
        code, out, err = cli("simulate", "gait1", "--cycles", text, "--rate", "10")
        assert code == 0 and "2 cycle(s) of 1 s" in out, err


def test_servo_refuses_part_of_a_cycle_saying_why(cli):
    code, _, err = cli("servo", "check", "gait1", "--cycles", "2.5")
    assert code == 2
    assert err.strip() == ("rollerblader servo check: error: --cycles: got 2.5, expected a whole "
                           "number of cycles in 1..100000 (playback ends each cycle where it "
                           "began)")


# -- the API checks values; the CLI names the flag ------------------------------------
@pytest.mark.parametrize("argv, says", [
    (["render", "demo:circle", "--out", "v.mp4", "--noise", "-1"],
     "rollerblader render: error: --noise: got -1.0, expected a finite number >= 0 and <= 100"),
    (["servo", "play", "gait1", "--dry-run", "--voltage", "9"],
     "rollerblader servo play: error: --voltage: got 9.0, expected a finite number >= 4.8 and "
     "<= 6"),
    (["simulate", "gait1", "--rate", "0"],
     "rollerblader simulate: error: --rate: got 0.0, expected a finite number > 0 and <= "
     "100000"),
    (["compare", "s.csv", "s.csv", "--align-window", "-1"],
     "rollerblader compare: error: --align-window: got -1.0, expected a finite number >= 0"),
])
def test_api_range_errors_name_the_flag_that_set_the_value(cli, tmp_path, argv, says):
    (tmp_path / "s.csv").write_text("t,x,y,theta\n0,0,0,0\n1,1,0,0\n")
    code, _, err = cli(*argv)
    assert code == 2 and err.strip() == says
    assert files(tmp_path) == ["s.csv"]
