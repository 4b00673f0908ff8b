"""The Python API against independent numbers (OpenSim 4.6 fixtures) and
against itself (step-wise simulation = whole runs, batch = single, reset =
fresh), and its errors."""

import csv

import numpy as np
import pytest

import brachium
from conftest import FIXTURES, REPO


def _fixture_rows(name):
    with open(FIXTURES / "opensim" / name) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def test_embedded_arm26_is_the_shipped_model(arm26):
    loaded = brachium.Model.load(REPO / "models" / "arm26")
    assert arm26.mtc_names == loaded.mtc_names == ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA", "BRD"]
    assert arm26.max_isometric_force_n == loaded.max_isometric_force_n
    q = np.radians(np.arange(0.0, 131.0, 10.0))
    assert np.array_equal(arm26.geometry(q)["lever_arm_m"], loaded.geometry(q)["lever_arm_m"])


def test_lever_arms_match_opensim(arm26):
    # OpenSim 4.6 computeMomentArm, arm26 + BRD, shoulder 0 (tools/opensim/geometry_fixtures.py);
    # round 1's bound for the Rust geometry is 0.21 mm.
    rows = _fixture_rows("geometry_shoulder0.csv")
    q = np.radians([float(r["elbow_deg"]) for r in rows])
    g = arm26.geometry(q)
    worst = 0.0
    for k, name in enumerate(arm26.mtc_names):
        ref = np.array([float(r[f"{name}_elbow_moment_arm_m"]) for r in rows])
        worst = max(worst, float(np.max(np.abs(g["lever_arm_m"][:, k] - ref))))
    assert worst < 0.25e-3, f"worst lever-arm difference {worst * 1e3:.3f} mm"


def test_isometric_torque_matches_opensim(arm26):
    # OpenSim 4.6 equilibrated isometric torque (tools/opensim/closed_loop_fixtures.py):
    # the Rust test's bound, 2 %, with its settings (Thelen 2003, BRD off, excitations through activation dynamics).
    for r in _fixture_rows("isometric_torque.csv"):
        out = brachium.isometric(
            arm26, np.radians([float(r["elbow_deg"])]), f"{r['group']}=1", hold_s=0.05, as_activation=False, muscle_model="thelen2003", exclude=["BRD"]
        )
        ref = float(r["mtc_torque_nm"])
        assert abs(out["mtc_torque_nm"][0] - ref) <= 0.02 * abs(ref), (r["group"], r["elbow_deg"], out["mtc_torque_nm"][0], ref)


def test_stepwise_isometric_equals_the_whole_run(arm26):
    # The same engine through two doors: 100 steps of a locked lever equal
    # isometric(hold_s = 0.05), bit for bit.
    u = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0])
    whole = brachium.isometric(arm26, np.array([1.5]), u, hold_s=0.05, as_activation=False)
    sim = brachium.Simulation(arm26, mode="isometric", elbow_rad=1.5, excitations=u)
    sim.step(u, 100)
    s = sim.state()
    assert s["mtc_torque_nm"] == whole["mtc_torque_nm"][0]
    assert s["dynamometer_torque_nm"] == whole["torque_nm"][0]
    assert sim.time_s == pytest.approx(0.05, abs=1e-15)


def test_reset_equals_a_fresh_simulation(arm26):
    rng = np.random.default_rng(3)
    actions = rng.uniform(0, 1, (30, 7))
    used = brachium.Simulation(arm26, mode="free", elbow_rad=0.4, dt_s=1e-3)
    for a in actions:
        used.step(a, 10)
    used.reset(1.2, speed_rad_s=0.5)
    fresh = brachium.Simulation(arm26, mode="free", elbow_rad=1.2, speed_rad_s=0.5, dt_s=1e-3)
    for a in actions:
        assert np.array_equal(used.step(a, 10), fresh.step(a, 10))


def test_batch_equals_single_simulations(arm26):
    rng = np.random.default_rng(5)
    n = 5
    batch = brachium.SimulationBatch(arm26, n, mode="free", dt_s=1e-3)
    q0 = rng.uniform(0.3, 2.0, n)
    batch.reset(list(range(n)), q0, np.zeros(n))
    singles = [brachium.Simulation(arm26, mode="free", elbow_rad=q, dt_s=1e-3) for q in q0]
    for _ in range(20):
        u = rng.uniform(0, 1, (n, 7))
        obs = batch.step(u, 10)
        for i, s in enumerate(singles):
            assert np.array_equal(obs[i], s.step(u[i], 10))


def test_free_arm_falls_like_a_pendulum_with_relaxed_muscles(arm26):
    # Relaxed muscles, the forearm released at 90° under gravity: it extends
    # (the angle falls) and comes to rest at the lower stop or where passive
    # forces hold it; the dynamometer reads nothing but its stops.
    sim = brachium.Simulation(arm26, mode="free", elbow_rad=np.pi / 2)
    obs = sim.step(np.zeros(7), 2000)
    assert obs[0] < 0.5
    assert abs(obs[1]) < 1.0


def test_isokinetic_speed_and_shape(arm26):
    out = brachium.isokinetic(arm26, np.radians(10), np.radians(130), np.radians(60), "flexors=1", preactivate_s=0.3)
    moving = (out["time_s"] > 0.5) & (out["time_s"] < 2.0)
    assert np.allclose(out["elbow_speed_rad_s"][moving], np.radians(60), rtol=1e-6)
    assert out["force_n"].shape == (len(out["time_s"]), 7)
    assert np.all(out["torque_nm"][moving] > 0)


def test_bad_inputs_name_the_argument_and_the_fix(arm26):
    with pytest.raises(brachium.BrachiumError, match="excitations.*one value per MTC"):
        brachium.Simulation(arm26).step(np.zeros(6))
    with pytest.raises(brachium.BrachiumError, match="outside \\[0, 1\\]"):
        brachium.Simulation(arm26).step(np.full(7, 1.5))
    with pytest.raises(brachium.BrachiumError, match="elbow_rad.*outside the elbow's range.*numpy.radians"):
        arm26.geometry(np.array([90.0]))
    with pytest.raises(brachium.BrachiumError, match="dt_s"):
        brachium.Simulation(arm26, dt_s=float("nan"))
    with pytest.raises(brachium.BrachiumError, match="mode.*free, isometric, isotonic or isokinetic"):
        brachium.Simulation(arm26, mode="isokinematic")
    with pytest.raises(brachium.BrachiumError, match="speed_rad_s.*only a free arm"):
        brachium.Simulation(arm26, mode="isometric").reset(1.0, speed_rad_s=1.0)
    with pytest.raises(brachium.BrachiumError, match="levels"):
        brachium.isometric(arm26, np.array([1.0]), "flexors=2")
    with pytest.raises(brachium.BrachiumError, match="model.toml"):
        brachium.Model.load(REPO / "python")
    with pytest.raises(brachium.BrachiumError, match="effect"):
        brachium.synth_session(REPO / "target" / "never-written", effect="telepathy")
    assert not (REPO / "target" / "never-written").exists()


def test_leapfrog_coupling_keeps_a_tenth_of_a_degree_at_5_ms(arm26):
    # Expected: the Rust convergence study (tests/coupling.rs, the README's
    # table): the free sweep from 30° with flexors at 0.2 and extensors at
    # 0.12 is 0.027° off the converged motion at 5 ms with the leapfrog
    # coupling, 0.35° with the trapezoidal one. Reference: leapfrog at 0.1 ms.
    u = np.array([0.2 if "flexors" in g else 0.12 for g in arm26.mtc_groups])

    def sweep(dt_s, coupling):
        sim = brachium.Simulation(arm26, mode="free", elbow_rad=np.radians(30), dt_s=dt_s, excitations=u, coupling=coupling)
        return np.array([sim.step(u, n_steps=round(0.01 / dt_s))[0] for _ in range(100)])

    reference = sweep(1e-4, "leapfrog")
    leapfrog = np.degrees(np.abs(sweep(5e-3, "leapfrog") - reference)).max()
    trapezoidal = np.degrees(np.abs(sweep(5e-3, "trapezoidal") - reference)).max()
    assert leapfrog < 0.05, leapfrog
    assert 0.2 < trapezoidal < 0.5, trapezoidal
    with pytest.raises(brachium.BrachiumError, match="coupling"):
        brachium.Simulation(arm26, coupling="verlet")
    with pytest.raises(brachium.BrachiumError, match="exclude"):
        brachium.Simulation(arm26, exclude=["BRX"])
