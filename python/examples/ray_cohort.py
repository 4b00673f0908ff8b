"""Calibrate (and discover on) a cohort of synthetic subjects as Ray tasks.

Each subject is one task that writes its own synthetic session on the
worker, calibrates and runs discovery, so the script runs unchanged on a
laptop (`ray.init(num_cpus=2)`, the default here) or on a cluster
(`--address auto`). Prints each subject's strengths and discovery answer,
and checks the Ray results equal a serial run when `--check-serial` is given.

Usage: python examples/ray_cohort.py [--subjects 4] [--address auto] [--check-serial]
"""

import argparse
import time

import ray

from brachium import cohort

EFFECTS = ["strength", "none", "delay", "history", "torque_offset", "fatigue", "strength=0.8", "session_fatigue"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--subjects", type=int, default=4)
    p.add_argument("--address", default=None, help="a Ray cluster's address (default: a local two-CPU Ray)")
    p.add_argument("--check-serial", action="store_true")
    a = p.parse_args()
    subjects = [cohort.Subject(effect=EFFECTS[k % len(EFFECTS)], seed=k + 1) for k in range(a.subjects)]
    if a.address:
        ray.init(address=a.address)
    else:
        ray.init(num_cpus=2, include_dashboard=False)
    t0 = time.perf_counter()
    results = cohort.run(subjects, use_ray=True, discover=True)
    print(f"{len(subjects)} subjects in {time.perf_counter() - t0:.1f} s on Ray")
    for s, r in zip(subjects, results):
        est = {e["label"]: round(e["value"], 3) for e in r["calibration"]["estimates"]}
        print(f"{s.effect:>16} seed {s.seed}: strengths {est.get('strength[flexors]')} / {est.get('strength[extensors]')}, discovery: {r['discovery']['answer_label']}")
    if a.check_serial:
        assert cohort.run(subjects, discover=True) == results, "Ray and serial results differ"
        print("Ray results equal the serial run")


if __name__ == "__main__":
    main()
