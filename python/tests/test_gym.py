"""vrcsim.gym.FormationEnv: Gymnasium's checker, seeded episodes, rewards and terminations."""

import numpy as np
from gymnasium.utils.env_checker import check_env

from vrcsim.gym import OBSERVATION_COLUMNS, FormationEnv


def test_the_environment_passes_gymnasiums_checker():
    check_env(FormationEnv("paper-fig11"), skip_render_check=True)
    check_env(FormationEnv("two-teams", residual=True), skip_render_check=True)


def test_spaces_match_the_followers():
    env = FormationEnv("two-teams")
    assert env.followers == 4
    assert env.observation_space.shape == (4 * len(OBSERVATION_COLUMNS),)
    assert env.action_space.shape == (8,)
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)


def test_a_seeded_episode_repeats_exactly():
    def episode(seed):
        env = FormationEnv("paper-fig11", max_steps=200)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            out.append(np.append(obs, reward))
            done = terminated or truncated
        return np.concatenate(out)

    assert np.array_equal(episode(3), episode(3))
    assert not np.array_equal(episode(3), episode(4))


def test_holding_the_slots_earns_more_than_driving_away_and_time_truncates():
    env = FormationEnv("paper-fig11", residual=True, max_steps=100)
    env.reset(seed=0)
    held = sum(env.step(np.zeros(env.action_space.shape, np.float32))[1] for _ in range(50))
    env.reset(seed=0)
    away = np.tile(np.array([-1.0, 0.0], np.float32), env.followers)
    fled = sum(env.step(away)[1] for _ in range(50))
    assert held > fled
    steps, truncated = 50, False
    while not truncated:
        *_, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        steps += 1
        assert not terminated
    assert steps == 100


def test_a_zero_residual_is_vrcsims_own_run():
    env = FormationEnv("paper-fig11", residual=True, frame_skip=1)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    done = False
    while not done:
        *_, terminated, truncated, info = env.step(zero)
        done = terminated or truncated
    import vrcsim

    plain = vrcsim.World("paper-fig11", seed=env.world.summary()["seed"])
    plain.run()
    assert np.array_equal(env.world.poses(), plain.poses())


def test_a_zero_residual_holds_the_formation_to_the_goal_without_a_contact():
    env = FormationEnv("paper-fig11", residual=True)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(zero)
    assert terminated and not truncated
    assert info["stop_reason"] == "goal_reached" and info["contacts"] == 0
    assert reward > -0.5, "the go-to-slot law ends near the slots"
