"""Environment steps per second of brachium/Elbow-v0 with random actions
(one env step = 10 ms simulated), single and vectorised, for each coupling
and physics step, and the elbow-angle error of each against a converged
reference (leapfrog, 0.05 ms) over the same 2 s of excitations changing
every 10 ms.

Usage: python benchmarks/env_speed.py [--steps 5000]
"""

import argparse
import time

import gymnasium as gym
import numpy as np

import brachium  # noqa: F401  (registers the environment)
from brachium.envs import ElbowEnv, ElbowVectorEnv


def single(dt_s, coupling, steps):
    env = ElbowEnv(task="reach", dt_s=dt_s, coupling=coupling)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(0, 1, (steps, 7)).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        if env.step(a)[3]:
            env.reset()
    return steps / (time.perf_counter() - t0)


def vector(dt_s, coupling, steps, n):
    env = ElbowVectorEnv(num_envs=n, task="reach", dt_s=dt_s, coupling=coupling)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(0, 1, (steps // n, n, 7)).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    return (steps // n) * n / (time.perf_counter() - t0)


def angle_error_deg(dt_s, coupling, reference=5e-5):
    arm = brachium.Model.arm26()

    def run(dt, coupling):
        sim = brachium.Simulation(arm, mode="free", elbow_rad=0.8, dt_s=dt, coupling=coupling)
        n = int(round(0.01 / dt))
        q = []
        for i in range(200):
            t = i * 0.01
            u = np.zeros(7)
            u[3:7] = 0.1 + 0.1 * np.sin(2 * np.pi * t)
            u[0:3] = 0.05 + 0.05 * np.cos(2 * np.pi * 0.7 * t)
            q.append(sim.step(u, n)[0])
        return np.array(q)

    return float(np.degrees(np.max(np.abs(run(dt_s, coupling) - run(reference, "leapfrog")))))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=5000)
    a = p.parse_args()
    print("coupling     dt_s   max_angle_error_deg  single_steps_per_s  vector32_steps_per_s")
    for coupling, dt in (("trapezoidal", 5e-4), ("trapezoidal", 1e-3), ("trapezoidal", 2e-3), ("leapfrog", 2e-3), ("leapfrog", 2.5e-3), ("leapfrog", 5e-3)):
        print(f"{coupling:12} {dt:.4f} {angle_error_deg(dt, coupling):20.3f} {single(dt, coupling, a.steps):19.0f} {vector(dt, coupling, a.steps * 4, 32):21.0f}")
    _ = gym  # gymnasium is what the environment plugs into


if __name__ == "__main__":
    main()
