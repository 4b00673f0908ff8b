#!/usr/bin/env python3
"""Side-by-side speed of OpenSim 4.6 and brachium on the same free movement:
arm26, shoulder locked at 0, the elbow released at rest at 30 deg, flexors
excited at 0.2 and extensors at 0.12 for 1 s (the `sweep` movement of
examples/step_convergence.rs, and two more). OpenSim's arm26 has six MTCs,
brachium's seven: brachium's brachioradialis is excluded (it exerts no force,
but its pipeline still runs, so brachium does slightly more work).

Each side runs in a process of its own, timed whole (interpreter start,
import, model load, set-up, integration) and by its parts (printed by the
process; the integration is one call over the whole second, OpenSim's
`integrate(1.0)` with its logging off, brachium's `step(u, n_steps)`); the
fastest of --repeat processes counts. The angles come from one more process
that stops every 10 ms: OpenSim's Manager (RK-Merson, accuracy 1e-5, its default, and
1e-8), brachium's trapezoidal coupling at 0.5 ms (the default) and the
leapfrog at 5 ms (`SimOptions::fast`). The elbow angles every 10 ms are
compared with OpenSim's at 1e-8 as a check that both ran the movement.

Usage:
  OSIM_PYTHON=/path/venv-with-opensim/bin/python \\
  BRACHIUM_PYTHON=target/python-venv/bin/python \\
  python tools/opensim/speed_comparison.py [--repeat 3]
(`pip install opensim==4.6 numpy` in the first venv; `tools/test` builds the second.)
"""
import argparse, json, math, os, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OSIM_MODEL = os.path.join(ROOT, "models", "arm26", "source", "arm26.osim")

OPENSIM_RUN = r'''
import json, sys, time
t0 = time.perf_counter()
import opensim as osim
osim.Logger.setLevelString("warn")  # the Manager logs every integrate() call otherwise
sys.path.insert(0, "tools/opensim")
from free_movement_fixtures import released_forearm
t_import = time.perf_counter()
accuracy, flex, ext, start = (float(x) for x in sys.argv[2:6])
model, state, elbow = released_forearm(flex, ext, start, sys.argv[1])
t_setup = time.perf_counter()
manager = osim.Manager(model)
manager.setIntegratorAccuracy(accuracy)
manager.initialize(state)
if sys.argv[6] == "time":
    manager.integrate(1.0)  # one call: the integrator keeps its step size throughout
    angles = []
else:
    angles = [elbow.getValue(manager.integrate(0.01 * k)) for k in range(1, 101)]
t_end = time.perf_counter()
print(json.dumps({"import_s": t_import - t0, "setup_s": t_setup - t_import, "integrate_s": t_end - t_setup, "angles": angles}))
'''

BRACHIUM_RUN = r'''
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import brachium
t_import = time.perf_counter()
dt, coupling = float(sys.argv[1]), sys.argv[2]
flex, ext, start = (float(x) for x in sys.argv[3:6])
arm = brachium.Model.arm26()
u = np.array([flex if "flexors" in g else ext for g in arm.mtc_groups])
sim = brachium.Simulation(arm, mode="free", elbow_rad=np.radians(start), dt_s=dt, excitations=u, coupling=coupling, exclude=["BRD"])
t_setup = time.perf_counter()
if sys.argv[6] == "time":
    sim.step(u, n_steps=round(1.0 / dt))
    angles = []
else:
    angles = [float(sim.step(u, n_steps=round(0.01 / dt))[0]) for _ in range(100)]
t_end = time.perf_counter()
print(json.dumps({"import_s": t_import - t0, "setup_s": t_setup - t_import, "integrate_s": t_end - t_setup, "angles": angles}))
'''


# (name, [flexor excitation, extensor excitation, start angle in degrees])
MOVEMENTS = [
    ("sweep: flexors 0.2, extensors 0.12 from 30°", ["0.2", "0.12", "30"]),
    ("co-contraction: flexors and extensors 0.6 from 60°", ["0.6", "0.6", "60"]),
    ("full flexion effort from 10° (into the stop)", ["1.0", "0.02", "10"]),
]


def run(python, code, args):
    t0 = time.perf_counter()
    out = subprocess.run([python, "-c", code, *args], check=True, capture_output=True, text=True, cwd=ROOT)
    whole = time.perf_counter() - t0
    r = json.loads(out.stdout.strip().splitlines()[-1])
    r["whole_s"] = whole
    return r


def best(python, code, args, repeat):
    """The fastest of `repeat` timed processes (one call over the whole
    second), with the angles from one more process sampling every 10 ms."""
    runs = [run(python, code, [*args, "time"]) for _ in range(repeat)]
    fastest = min(runs, key=lambda r: r["integrate_s"]) | {"whole_s": min(r["whole_s"] for r in runs)}
    return fastest | {"angles": run(python, code, [*args, "angles"])["angles"]}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    osim_py = os.environ.get("OSIM_PYTHON", sys.executable)
    brachium_py = os.environ.get("BRACHIUM_PYTHON", sys.executable)
    for movement, levels in MOVEMENTS:
        rows = [
            ("OpenSim 4.6, RK-Merson 1e-5", best(osim_py, OPENSIM_RUN, [OSIM_MODEL, "1e-5", *levels], a.repeat)),
            ("OpenSim 4.6, RK-Merson 1e-8", best(osim_py, OPENSIM_RUN, [OSIM_MODEL, "1e-8", *levels], a.repeat)),
            ("brachium, trapezoidal 0.5 ms", best(brachium_py, BRACHIUM_RUN, ["5e-4", "trapezoidal", *levels], a.repeat)),
            ("brachium, leapfrog 5 ms", best(brachium_py, BRACHIUM_RUN, ["5e-3", "leapfrog", *levels], a.repeat)),
        ]
        reference = rows[1][1]["angles"]
        base = rows[0][1]
        excursion = math.degrees(max(reference) - min(reference))
        print(f"\n{movement} (OpenSim's elbow sweeps {excursion:.1f}°)")
        print(f"{'run':30} {'whole process s':>15} {'import s':>9} {'set-up s':>9} {'1 s simulated, s':>17} {'vs OpenSim 1e-5':>16} {'max |Δ elbow| vs OpenSim 1e-8, °':>33}")
        for name, r in rows:
            diff = max(abs(x - y) for x, y in zip(r["angles"], reference))
            print(f"{name:30} {r['whole_s']:15.3f} {r['import_s']:9.3f} {r['setup_s']:9.4f} {r['integrate_s']:17.5f} {base['integrate_s'] / r['integrate_s']:15.0f}x {math.degrees(diff):33.3f}")


if __name__ == "__main__":
    main()
