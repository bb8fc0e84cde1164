"""Synthesis stops on counts (same command, same file on a busy machine) and reports the
cycle map; synthesised periodic gaits do, from rest, what they claim."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from rollerblader.gaits import load_gait
from rollerblader.model.robot import Robot
from rollerblader.simulation import simulate
from rollerblader.synthesis import Target, synthesize
from rollerblader.synthesis.cycle_map import admissible, cycle_map
from rollerblader.synthesis.target import size

ROBOT = Robot()
BUSY_SECONDS = 300  # the load's own bound, should the teardown never run


@pytest.fixture
def two_busy_processes():
    """Two processes spinning on the CPU (this machine has two cores), each bounded in
    time by itself, killed at teardown."""
    spin = f"import time\nt = time.time()\nwhile time.time() - t < {BUSY_SECONDS}: pass\n"
    procs = [subprocess.Popen([sys.executable, "-c", spin]) for _ in range(2)]
    time.sleep(0.5)
    assert all(p.poll() is None for p in procs)
    yield procs
    for p in procs:
        p.kill()
        p.wait(timeout=10)


def _run(cli, tmp_path, name):
    out, rep = tmp_path / f"{name}.toml", tmp_path / f"{name}.json"
    code, _, err = cli("synthesize", "--target", "0.25,0.125,0", "--from-rest", "4",
                       "--cost", "servo-speed", "--budget", "250", "--out", out,
                       "--json", rep)
    assert code == 0, err
    return out.read_bytes(), json.loads(rep.read_text())


def test_the_same_command_gives_the_same_file_beside_two_busy_processes(cli, tmp_path,
                                                                         request):
    quiet, rep_quiet = _run(cli, tmp_path, "quiet")
    request.getfixturevalue("two_busy_processes")
    busy, rep_busy = _run(cli, tmp_path, "busy")
    assert busy == quiet
    assert rep_busy["simulations"] == rep_quiet["simulations"]
    assert rep_busy["stages"] == rep_quiet["stages"]
    # the budget was what stopped it (so a wall-time stop would have differed), said once
    # and without a contradiction
    assert rep_quiet["simulations"] >= 250
    said = [s for s in rep_quiet["stages"] if "budget" in s]
    assert len(said) == 1 and "inf" not in " ".join(rep_quiet["stages"])


@pytest.mark.parametrize("value", ["9.5", "10", "abc", "2000000"])
def test_a_bad_budget_names_the_flag(cli, tmp_path, value):
    code, _, err = cli("synthesize", "--target", "0.1,0,0", "--budget", value, "--out",
                       tmp_path / "g.toml")
    assert code == 2 and "--budget" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "g.toml").exists()


# -- the cycle map ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def type1_straight():
    """A periodic Type I gait for (0.30, 0, 0) per cycle (the orbit must attract)."""
    return synthesize(Target(0.3, 0.0, 0.0), "type1", choose=False)


def test_the_cycle_maps_jacobian_is_how_a_start_error_grows(type1_straight):
    # independent of the finite differences inside cycle_map: a start 1e-4 off the orbit
    # (along every free direction at once), simulated for three cycles at another
    # tolerance; the error after k cycles must be the Jacobian's k-th power applied to it
    res = type1_straight
    m = res.stability
    assert m is not None and m.jacobian.shape == (m.basis.shape[1],) * 2
    xi0, basis = admissible(ROBOT, res.gait, res.initial_velocity)
    dz0 = 1e-4 * np.ones(basis.shape[1]) / np.sqrt(basis.shape[1])
    run = simulate(ROBOT, res.gait, cycles=3, initial_velocity=xi0 + basis @ dz0,
                   rtol=1e-11, atol=1e-13)
    dz = (run.cycle_xi - xi0) @ basis
    assert np.allclose(dz[0], dz0, rtol=1e-9, atol=1e-14)
    # the state stays on the blades' free directions (nothing off the basis)
    assert np.allclose(run.cycle_xi - xi0, dz @ basis.T, atol=1e-9)
    for k in (1, 2, 3):
        expect = np.linalg.matrix_power(m.jacobian, k) @ dz0
        assert np.linalg.norm(dz[k] - expect) <= 3e-3 * np.linalg.norm(expect) + 1e-10
    # and the spectral radius is what the multipliers say
    assert m.spectral_radius == pytest.approx(np.abs(np.linalg.eigvals(m.jacobian)).max())


def test_a_synthesised_orbit_attracts_and_is_reached_from_rest(type1_straight, cli,
                                                               tmp_path):
    res = type1_straight
    assert res.attracting and res.stability.stability_margin > 0
    d = res.to_dict()
    assert len(d["multipliers"]) == res.stability.basis.shape[1]
    assert d["stability_margin"] == pytest.approx(
        1 - max(np.hypot(*m) for m in d["multipliers"]))
    # the gait file, read back and simulated from rest through the real CLI
    path = tmp_path / "t1.toml"
    path.write_text("".join(f"# {r}\n" for r in res.report(timing=False).splitlines()))
    from rollerblader._io import dumps_toml
    with open(path, "a") as f:
        f.write(dumps_toml(res.gait.to_dict()))
    code, _, err = cli("simulate", path, "--cycles", "30", "--json", tmp_path / "s.json")
    assert code == 0, err
    run = simulate(ROBOT, load_gait(path), cycles=30)
    disp = run.cycle_displacements()
    off = [size(g - res.target.vector) / res.target.size for g in disp]
    assert off[-1] <= 0.01
    settle = res.settle_cycles
    assert settle is not None and all(o <= 0.01 for o in off[settle:])


def test_a_two_blade_gait_from_rest_reports_its_map_at_rest():
    res = synthesize(Target(0.2, 0.0, 0.1), "type2", choose=False)
    st = res.stability
    assert st is not None and np.allclose(st.velocity, st.next_velocity, atol=1e-8)
    assert res.settle_cycles == 0  # a two-blade periodic gait starts on its orbit
    assert res.to_dict()["stability_margin"] == pytest.approx(1 - st.spectral_radius)
    m = cycle_map(ROBOT, res.gait)
    assert np.allclose(m.jacobian, st.jacobian, rtol=1e-4, atol=1e-7)
