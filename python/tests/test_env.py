"""brachium/Elbow-v0: Gymnasium's checker, the documented reward and
observation, seeding, and the vector form against single environments."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import brachium  # noqa: F401  (registers brachium/Elbow-v0)
from brachium.envs import ElbowEnv, ElbowVectorEnv


@pytest.mark.parametrize("task", ["reach", "hold", "track"])
def test_check_env_passes(task):
    env = gym.make("brachium/Elbow-v0", task=task)
    check_env(env.unwrapped, skip_render_check=True)


def test_reward_and_observation_are_as_documented():
    env = ElbowEnv(task="reach")
    obs, info = env.reset(seed=11)
    assert obs.shape == (26,) and obs.dtype == np.float32
    u = np.linspace(0.1, 0.7, 7).astype(np.float32)
    obs, reward, terminated, truncated, info = env.step(u)
    u64 = u.astype(np.float64)
    expected = -abs(info["elbow_rad"] - info["target_rad"]) - 0.1 * float(np.mean(u64 * u64))
    assert reward == pytest.approx(expected, rel=1e-6)
    assert info["time_s"] == pytest.approx(0.01)
    assert not terminated and not truncated
    assert obs[-2] == np.float32(info["target_rad"])


def test_episode_lengths():
    env = ElbowEnv(task="reach", episode_s=0.5)
    env.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        if env.step(env.action_space.sample())[3]:
            break
    assert steps == 50
    # track: 0.5 s hold + 90° at 180 °/s + 0.5 s hold = 1.5 s = 150 steps.
    assert ElbowEnv(task="track", speed_deg_s=180.0).max_steps == 150


def test_track_target_follows_the_isokinetic_profile():
    env = ElbowEnv(task="track", speed_deg_s=60.0)
    env.reset(seed=1)
    a, b = env._a, env._b
    q = [env.step(np.zeros(7, np.float32))[4]["target_rad"] for _ in range(env.max_steps)]
    speeds = np.diff(q) / 0.01
    moving = np.abs(speeds) > 1e-9
    assert np.allclose(np.abs(speeds[moving]), math.radians(60.0), rtol=1e-9, atol=1e-12)
    assert q[0] == a and q[-1] == pytest.approx(b)


def test_hold_task_loads_the_arm():
    # Relaxed muscles cannot hold the 5 N m load: the arm is pushed into extension.
    env = ElbowEnv(task="hold", load_nm=5.0)
    obs, _ = env.reset(seed=2, options={"elbow_rad": 1.2})
    for _ in range(50):
        obs, *_ = env.step(np.zeros(7, np.float32))
    assert obs[0] < 1.0


def test_same_seed_same_bytes():
    def run(seed):
        env = ElbowEnv(task="reach")
        env.reset(seed=seed)
        env.action_space.seed(seed)
        return np.concatenate([env.step(env.action_space.sample())[0] for _ in range(30)])

    assert run(4).tobytes() == run(4).tobytes()
    assert run(4).tobytes() != run(5).tobytes()


def test_vector_env_steps_like_single_envs():
    n = 3
    venv = gym.make_vec("brachium/Elbow-v0", num_envs=n, vectorization_mode="vector_entry_point", task="reach", episode_s=0.2)
    assert isinstance(venv.unwrapped, ElbowVectorEnv)
    venv.reset(seed=7)
    start = venv.unwrapped._batch.observe()[:, 0]
    singles = [ElbowEnv(task="reach", episode_s=0.2) for _ in range(n)]
    for i, e in enumerate(singles):
        e.reset(options={"elbow_rad": float(start[i]), "target_rad": float(venv.unwrapped._a[i])})
    rng = np.random.default_rng(0)
    for k in range(20):
        u = rng.uniform(0, 1, (n, 7)).astype(np.float32)
        vobs, vrew, _, vtrunc, infos = venv.step(u)
        for i, e in enumerate(singles):
            sobs, srew, _, strunc, _ = e.step(u[i])
            assert vtrunc[i] == strunc
            if strunc:
                assert np.array_equal(infos["final_obs"][i], sobs)
            else:
                assert np.array_equal(vobs[i], sobs)
                assert vrew[i] == pytest.approx(srew, rel=1e-12)
        if vtrunc.any():
            break
    assert k == 19


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="task"):
        ElbowEnv(task="juggle")
    with pytest.raises(ValueError, match="speed_deg_s"):
        ElbowEnv(task="track", speed_deg_s=90.0)
    with pytest.raises(ValueError, match="whole number of physics steps"):
        ElbowEnv(frame_s=0.0105)
