"""The Gymnasium environment: the checker, determinism, the baselines, the batch."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import twin
from twin import env as tenv


def _episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    trace = [np.asarray(obs).tobytes()]
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        trace.append(np.asarray(obs).tobytes() + np.float64(r).tobytes())
        if term or trunc:
            return b"".join(trace), info


def test_check_env_passes():
    env = gym.make("twin/PegInsert-v0", shape="square", chamfer=False)
    check_env(env.unwrapped, skip_render_check=True)
    check_env(tenv.PegInsertEnv(obs="dict"), skip_render_check=True)


def test_image_observation_and_render():
    env = gym.make("twin/PegInsert-v0", obs="image", render_mode="rgb_array")
    obs, _ = env.reset(seed=3)
    assert obs["image"].shape == (120, 160) and obs["image"].dtype == np.uint8
    assert env.observation_space.contains(obs)
    assert env.render().shape == (120, 160, 3)


def test_same_seed_same_episode_byte_for_byte():
    env = tenv.PegInsertEnv(shape="square", chamfer=True)
    scripted = tenv.scripted_policy(env)
    a, info_a = _episode(env, scripted, 11)
    b, info_b = _episode(env, scripted, 11)
    assert a == b and info_a == info_b
    c, _ = _episode(env, scripted, 12)
    assert c != a
    r1, _ = _episode(env, tenv.random_policy(env, 5), 11)
    r2, _ = _episode(env, tenv.random_policy(env, 5), 11)
    assert r1 == r2


def test_terminated_at_three_quarters_and_truncated_at_140():
    env = tenv.PegInsertEnv(shape="circle", chamfer=True, start_error=(0.3, -0.2, 0.0, 0.0))
    _, info = _episode(env, tenv.scripted_policy(env), 1)
    assert info["success"] and info["steps"] <= 140
    obs = env._episode.observation()
    assert obs[6] >= 0.75 * 40 - 0.1 - 1e-9
    idle = lambda _obs: np.zeros(4)  # noqa: E731
    _, info = _episode(env, idle, 1)
    assert not info["success"] and info["steps"] == 140


def test_bad_actions_raise_env_error():
    env = tenv.PegInsertEnv()
    env.reset(seed=1)
    with pytest.raises(twin.EnvError):
        env.step(np.zeros(3))
    with pytest.raises(twin.EnvError):
        env._episode.step("down")
    with pytest.raises(twin.EnvError):
        tenv.PegInsertEnv(shape="hexagon")
    with pytest.raises(twin.EnvError):
        tenv.PegInsertEnv(pace=-1)
    # Not finite: held still, no crash.
    obs, *_ = env.step(np.array([np.nan, np.inf, -np.inf, np.nan]))
    assert np.all(np.isfinite(obs))


def test_batch_steps_as_the_single_environments_do():
    batch = tenv.PegInsertBatch(3, threads=2, seed=20, chamfer=True)
    single = [tenv.PegInsertEnv(chamfer=True) for _ in range(3)]
    obs = batch.reset()
    for i, e in enumerate(single):
        o, _ = e.reset(seed=20 + i)
        assert o.tobytes() == obs[i].tobytes()
    for _ in range(20):
        actions = np.stack([e.scripted_action() for e in single])
        obs, rew, *_ = batch.step(actions)
        for i, e in enumerate(single):
            o, r, *_ = e.step(actions[i])
            assert o.tobytes() == obs[i].tobytes() and r == rew[i]


def test_baselines_over_100_seeds(capsys):
    seeds = range(100)
    rows = []
    for options in (dict(shape="square", chamfer=False), dict(shape="square", chamfer=True)):
        scripted = tenv.evaluate(tenv.scripted_policy, seeds, **options)
        random = tenv.evaluate(lambda e: tenv.random_policy(e, 0), seeds, **options)
        rows.append((options, scripted, random))
    with capsys.disabled():
        for options, scripted, random in rows:
            hole = "chamfered" if options["chamfer"] else "chamferless"
            for name, f in (("scripted", scripted), ("random", random)):
                print(
                    f"\n{options['shape']} {hole} {name:>8}: success "
                    f"{100 * f['success_rate']:.0f}% of {f['episodes']}, mean steps "
                    f"{f['mean_steps']:.1f}, peak force mean {f['mean_peak_force_n']:.2f} N, "
                    f"max {f['max_peak_force_n']:.2f} N"
                )
    for options, scripted, random in rows:
        assert scripted["success_rate"] > random["success_rate"], options
    # The chamfer guides the peg: the controller's insertion fits in 140 steps. Into the
    # chamferless hole its spiral searches take longer (see docs/python.md).
    assert rows[1][1]["success_rate"] >= 0.7


def test_gymnasium_vector_env_runs_it():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("twin/PegInsert-v0") for _ in range(2)])
    obs, _ = envs.reset(seed=3)
    assert obs.shape == (2, 14)
    obs, reward, term, trunc, _ = envs.step(np.zeros((2, 4)))
    assert obs.shape == (2, 14) and reward.shape == (2,)
