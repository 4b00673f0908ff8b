"""MuJoCo's muscle actuator force on a grid of lengths and speeds: the
fixture of tests/contraction_models.rs's `mujoco_*` test
(tests/fixtures/mujoco_muscle_curves.csv).

Run:  python3 -m venv /tmp/mj && /tmp/mj/bin/pip install mujoco numpy
      /tmp/mj/bin/python tools/mujoco/muscle_curves.py

Each case is an MTC's Hill scales (F_max, l_opt, l_ts) with MuJoCo's curve
parameters; MuJoCo's lengthrange is l_ts + range * l_opt, so that its
L0 = (lengthrange[1] - lengthrange[0]) / (range[1] - range[0]) is l_opt
(brachium's mapping, src/muscle/contraction/mujoco.rs).
Columns: case, MTC length (m), lengthening speed (m/s), mju_muscleGain and
mju_muscleBias (N, MuJoCo's sign: negative pulls).
"""
import csv
import sys

import mujoco
import numpy as np

RANGE = (0.75, 1.05)  # MuJoCo's default `range`
CASES = {
    # arm26 BIClong's scales with MuJoCo's defaults (lmin 0.5, lmax 1.6, fpmax 1.3, fvmax 1.2), vmax 10 l_opt/s
    "defaults": dict(fmax=624.3, lopt=0.1157, lts=0.2723, lmin=0.5, lmax=1.6, vmax=10.0, fpmax=1.3, fvmax=1.2),
    # other curve parameters, MuJoCo's own vmax 1.5
    "custom": dict(fmax=1000.0, lopt=0.09, lts=0.15, lmin=0.4, lmax=1.8, vmax=1.5, fpmax=0.8, fvmax=1.5),
}

def main(path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        f.write(f"# mujoco {mujoco.__version__}, mju_muscleGain / mju_muscleBias; tools/mujoco/muscle_curves.py\n")
        w.writerow(["case", "length_m", "speed_m_per_s", "gain_n", "bias_n"])
        for name, c in CASES.items():
            lr = np.array([c["lts"] + RANGE[0] * c["lopt"], c["lts"] + RANGE[1] * c["lopt"]])
            prm = np.array([RANGE[0], RANGE[1], c["fmax"], 200.0, c["lmin"], c["lmax"], c["vmax"], c["fpmax"], c["fvmax"]])
            for norm_len in np.linspace(0.3, 2.1, 37):
                for norm_speed in (-1.2, -1.0, -0.6, -0.25, 0.0, 0.1, 0.3, 0.8):
                    length = c["lts"] + norm_len * c["lopt"]
                    speed = norm_speed * c["lopt"] * c["vmax"]
                    g = mujoco.mju_muscleGain(length, speed, lr, 0.0, prm)
                    b = mujoco.mju_muscleBias(length, lr, 0.0, prm)
                    w.writerow([name, repr(float(length)), repr(float(speed)), repr(float(g)), repr(float(b))])

if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/fixtures/mujoco_muscle_curves.csv")
