"""Gymnasium environments of the muscle-driven elbow: ``brachium/Elbow-v0``.

Action: the excitations of the model's MTCs (seven on arm26: TRIlong,
TRIlat, TRImed, BIClong, BICshort, BRA, BRD), each in [0, 1]. One
environment step holds them for 10 ms of simulated time (``frame_s``),
``frame_s / dt_s`` physics steps of brachium's full pipeline (activation
dynamics, Thelen 2003 contraction with elastic tendons, via-point and
wrapping paths, the rapier arm, the dynamometer). The physics step
``dt_s`` is 2.5 ms by default with the second-order ``leapfrog`` coupling:
the elbow angle then differs from a converged reference (leapfrog, 0.05 ms)
by at most 0.072° over 2 s of excitations changing every 10 ms (2 ms:
0.047°, 5 ms: 0.27°; the first-order ``trapezoidal`` coupling, the default
before: 0.67° at 2 ms, 0.15° at 0.5 ms; ``benchmarks/env_speed.py``).

Observation (float32): ``[elbow_rad, elbow_speed_rad_s, activation × MTCs,
force / F_max × MTCs, MTC length_m × MTCs, dynamometer_torque_nm,
target_rad, target_speed_rad_s]`` (26 values on arm26).

Tasks, chosen at make-time with ``task=``:

``reach``
    The forearm is free (gravity on, upper arm hanging, shoulder locked at
    ``shoulder_rad``). Start and target angles are drawn uniformly in
    [0.2, 2.0] rad at every reset; hold the target for ``episode_s`` (2 s).
``hold``
    The dynamometer in isotonic mode applies ``load_nm`` (default 5 N m)
    resisting flexion; the episode starts at the target, drawn in
    [0.5, 1.8] rad, and the arm must hold it against the load.
``track``
    The forearm is free and the target follows an isokinetic profile: held
    for 0.5 s at a start angle, then moving at ``speed_deg_s`` (60, 120 or
    180 °/s, default 60) to the end angle, then held for 0.5 s. Start and
    end are 20° and 110° in flexion or the reverse (drawn at reset).

Reward (every task): ``-|q - q*| - effort_weight · mean(u²)`` with the elbow
angle error in rad and ``effort_weight = 0.1``; no termination, truncation
after ``episode_s`` (``track``: the profile's duration). ``info`` carries
``time_s``, ``elbow_rad``, ``target_rad``, ``angle_error_rad`` and
``dynamometer_torque_nm``.

Seeding follows Gymnasium: ``reset(seed=s)`` draws starts and targets from
``self.np_random``; the simulation itself is deterministic, so the same seed
and actions give the same observations, bit for bit.

``ElbowVectorEnv`` steps ``num_envs`` arms in parallel in Rust (rayon, the
GIL released): ``gymnasium.make_vec("brachium/Elbow-v0", num_envs=N,
vectorization_mode="vector_entry_point")``. It resets an environment in the
same step that ends it (``AutoresetMode.SAME_STEP``), the last observation
in ``infos["final_obs"]``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from . import _native

ENV_ID = "brachium/Elbow-v0"
TASKS = ("reach", "hold", "track")
_DEG = math.pi / 180.0


def register_envs() -> None:
    """Register ``brachium/Elbow-v0`` (and its vector entry point) with Gymnasium."""
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="brachium.envs:ElbowEnv",
        vector_entry_point="brachium.envs:ElbowVectorEnv",
    )


class _Task:
    """A task's machine, its start and target draws and its target over time."""

    def __init__(self, name: str, *, episode_s: float, load_nm: float, speed_deg_s: float) -> None:
        if name not in TASKS:
            raise ValueError(f"task `{name}` is unknown: use one of {', '.join(TASKS)}")
        if not (isinstance(episode_s, (int, float)) and 0.01 <= episode_s <= 600.0):
            raise ValueError(f"episode_s = {episode_s}: give an episode of 0.01 to 600 s")
        if name == "hold" and not (0.0 < load_nm <= 300.0):
            raise ValueError(f"load_nm = {load_nm}: the hold task's load resists flexion with (0, 300] N m")
        if name == "track" and speed_deg_s not in (60.0, 120.0, 180.0):
            raise ValueError(f"speed_deg_s = {speed_deg_s}: the track task's Biodex speeds are 60, 120 and 180 °/s")
        self.name = name
        self.load_nm = float(load_nm)
        self.speed = speed_deg_s * _DEG
        self.hold_s = 0.5
        if name == "track":
            self.episode_s = 2 * self.hold_s + 90.0 * _DEG / self.speed
        else:
            self.episode_s = float(episode_s)

    @property
    def mode(self) -> str:
        return "isotonic" if self.name == "hold" else "free"

    def draw(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """(start angle, target parameter a, target parameter b) for an episode."""
        if self.name == "reach":
            return float(rng.uniform(0.2, 2.0)), float(rng.uniform(0.2, 2.0)), 0.0
        if self.name == "hold":
            q = float(rng.uniform(0.5, 1.8))
            return q, q, 0.0
        lo, hi = 20.0 * _DEG, 110.0 * _DEG
        a, b = (lo, hi) if rng.uniform() < 0.5 else (hi, lo)
        return a, a, b

    def targets(self, t: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`target` for arrays of environments (the same arithmetic, element by element)."""
        if self.name != "track":
            return a.copy(), np.zeros_like(a)
        s = np.copysign(self.speed, b - a)
        q = a + s * np.maximum(t - self.hold_s, 0.0)
        arrived = (q - b) * s >= 0.0
        moving = (t > self.hold_s) & ~arrived
        return np.where(arrived, b, q), np.where(moving, s, 0.0)

    def target(self, t: float, a: float, b: float) -> tuple[float, float]:
        """Target angle and speed at time t."""
        if self.name != "track":
            return a, 0.0
        s = math.copysign(self.speed, b - a)
        if t <= self.hold_s:
            return a, 0.0
        q = a + s * (t - self.hold_s)
        if (q - b) * s >= 0.0:
            return b, 0.0
        return q, s


def _observation_space(n_mtcs: int) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, shape=(3 + 3 * n_mtcs + 2,), dtype=np.float32)


class ElbowEnv(gym.Env):
    """The muscle-driven elbow as a Gymnasium environment (see the module docs).

    Keyword arguments (all optional): ``task`` (reach, hold, track),
    ``model`` (a :class:`brachium.Model`, default arm26), ``dt_s`` (physics
    step, default 2.5 ms; see the module docs), ``coupling`` (``leapfrog``,
    default, or ``trapezoidal``), ``frame_s`` (one env step, 10 ms), ``episode_s``,
    ``load_nm``, ``speed_deg_s``, ``shoulder_rad``, ``effort_weight``.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str = "reach",
        model: _native.Model | None = None,
        dt_s: float = 2.5e-3,
        frame_s: float = 0.01,
        episode_s: float = 2.0,
        load_nm: float = 5.0,
        speed_deg_s: float = 60.0,
        shoulder_rad: float = 0.0,
        effort_weight: float = 0.1,
        render_mode: str | None = None,
        coupling: str = "leapfrog",
    ) -> None:
        n = _configure(self, render_mode, task, model, dt_s, frame_s, episode_s, load_nm, speed_deg_s, effort_weight)
        self.action_space = spaces.Box(0.0, 1.0, shape=(n,), dtype=np.float32)
        self.observation_space = _observation_space(n)
        self._sim = _native.Simulation(
            self.model, mode=self.task.mode, elbow_rad=1.0, load_nm=load_nm if task == "hold" else 0.0, shoulder_rad=shoulder_rad, dt_s=dt_s, coupling=coupling
        )
        self._a = self._b = 1.0
        self._steps = 0

    def _obs(self, sim_obs: np.ndarray, t: float) -> tuple[np.ndarray, float]:
        q_star, w_star = self.task.target(t, self._a, self._b)
        obs = np.empty(sim_obs.shape[0] + 2, dtype=np.float32)
        obs[:-2] = sim_obs
        obs[-2] = q_star
        obs[-1] = w_star
        return obs, q_star

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        q0, self._a, self._b = self.task.draw(self.np_random)
        if options and "target_rad" in options:
            self._a = float(options["target_rad"])
        if options and "elbow_rad" in options:
            q0 = float(options["elbow_rad"])
        self._steps = 0
        obs, q_star = self._obs(self._sim.reset(q0), 0.0)
        return obs, self._info(obs, q_star)

    def step(self, action):
        # Actions outside the space are clipped to it (np.minimum/np.maximum: cheaper than np.clip).
        u = np.minimum(np.maximum(np.asarray(action, dtype=np.float64), 0.0), 1.0)
        sim_obs = self._sim.step(u, self.frame_skip)
        self._steps += 1
        obs, q_star = self._obs(sim_obs, self._steps * self.frame_s)
        reward = -abs(float(sim_obs[0]) - q_star) - self.effort_weight * float(u @ u) / u.shape[0]
        truncated = self._steps >= self.max_steps
        return obs, reward, False, truncated, self._info(obs, q_star)

    def _info(self, obs: np.ndarray, q_star: float) -> dict[str, float]:
        q = float(obs[0])
        return {
            "time_s": self._steps * self.frame_s,
            "elbow_rad": q,
            "target_rad": q_star,
            "angle_error_rad": q - q_star,
            "dynamometer_torque_nm": float(obs[-3]),
        }


def _configure(env, render_mode, task, model, dt_s, frame_s, episode_s, load_nm, speed_deg_s, effort_weight) -> int:
    """Set what the single and the vector environment share (task, model,
    frame, effort weight, episode length); returns the number of MTCs."""
    if render_mode is not None:
        raise ValueError(f"render_mode `{render_mode}`: brachium/Elbow-v0 does not render; record a run with the brachium CLI's --rrd")
    env.task = _Task(task, episode_s=episode_s, load_nm=load_nm, speed_deg_s=speed_deg_s)
    env.model = model if model is not None else _native.Model.arm26()
    env.frame_skip = _frame_skip(frame_s, dt_s)
    env.frame_s = env.frame_skip * dt_s
    env.effort_weight = float(effort_weight)
    env.max_steps = int(round(env.task.episode_s / env.frame_s))
    return len(env.model.mtc_names)


def _frame_skip(frame_s: float, dt_s: float) -> int:
    k = int(round(frame_s / dt_s))
    if k < 1 or abs(k * dt_s - frame_s) > 1e-9:
        raise ValueError(f"frame_s = {frame_s} s is not a whole number of physics steps of dt_s = {dt_s} s")
    return k


class ElbowVectorEnv(VectorEnv):
    """``num_envs`` elbows stepped in parallel in Rust (same arguments as :class:`ElbowEnv`)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(
        self,
        num_envs: int = 8,
        task: str = "reach",
        model: _native.Model | None = None,
        dt_s: float = 2.5e-3,
        frame_s: float = 0.01,
        episode_s: float = 2.0,
        load_nm: float = 5.0,
        speed_deg_s: float = 60.0,
        shoulder_rad: float = 0.0,
        effort_weight: float = 0.1,
        render_mode: str | None = None,
        coupling: str = "leapfrog",
    ) -> None:
        self.num_envs = int(num_envs)
        n = _configure(self, render_mode, task, model, dt_s, frame_s, episode_s, load_nm, speed_deg_s, effort_weight)
        self.single_action_space = spaces.Box(0.0, 1.0, shape=(n,), dtype=np.float32)
        self.single_observation_space = _observation_space(n)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self._batch = _native.SimulationBatch(
            self.model, self.num_envs, mode=self.task.mode, elbow_rad=1.0, load_nm=load_nm if task == "hold" else 0.0, shoulder_rad=shoulder_rad, dt_s=dt_s, coupling=coupling
        )
        self._a = np.ones(self.num_envs)
        self._b = np.ones(self.num_envs)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)

    def _targets(self) -> tuple[np.ndarray, np.ndarray]:
        return self.task.targets(self._steps * self.frame_s, self._a, self._b)

    def _obs(self, sim_obs: np.ndarray, q_star: np.ndarray, w_star: np.ndarray) -> np.ndarray:
        obs = np.empty((sim_obs.shape[0], sim_obs.shape[1] + 2), dtype=np.float32)
        obs[:, :-2] = sim_obs
        obs[:, -2] = q_star
        obs[:, -1] = w_star
        return obs

    def _restart(self, idx: np.ndarray) -> None:
        q0 = np.empty(len(idx))
        for j, i in enumerate(idx):
            q0[j], self._a[i], self._b[i] = self.task.draw(self.np_random)
        self._steps[idx] = 0
        self._batch.reset(list(map(int, idx)), q0, np.zeros(len(idx)))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._restart(np.arange(self.num_envs))
        return self._obs(self._batch.observe(), *self._targets()), {}

    def step(self, actions):
        u = np.ascontiguousarray(np.minimum(np.maximum(np.asarray(actions, dtype=np.float64), 0.0), 1.0))
        sim_obs = self._batch.step(u, self.frame_skip)
        self._steps += 1
        q_star, w_star = self._targets()
        obs = self._obs(sim_obs, q_star, w_star)
        rewards = -np.abs(sim_obs[:, 0] - q_star) - self.effort_weight * np.einsum("ij,ij->i", u, u) / u.shape[1]
        truncated = self._steps >= self.max_steps
        terminated = np.zeros(self.num_envs, dtype=bool)
        infos: dict[str, Any] = {}
        if truncated.any():
            idx = np.flatnonzero(truncated)
            infos["final_obs"] = np.array([obs[i] if truncated[i] else None for i in range(self.num_envs)], dtype=object)
            infos["_final_obs"] = truncated.copy()
            self._restart(idx)
            obs[idx] = self._obs(self._batch.observe(), *self._targets())[idx]
        return obs, rewards, terminated, truncated, infos
