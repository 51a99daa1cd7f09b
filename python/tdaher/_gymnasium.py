"""The Fetch envs as gymnasium.Env, for gymnasium.make("tdaher/FetchPush"); imported only where
gymnasium is installed. The spaces are gymnasium's own, so its env checker accepts them."""

import gymnasium
import numpy as np

from . import FetchEnv


class GymnasiumFetchEnv(FetchEnv, gymnasium.Env):
    def __init__(self, task, reward_type="sparse", render_mode=None):
        FetchEnv.__init__(self, task, reward_type)
        spaces = gymnasium.spaces
        goal = lambda: spaces.Box(-np.inf, np.inf, (3,), np.float64)  # noqa: E731
        self.observation_space = spaces.Dict({
            "observation": spaces.Box(-np.inf, np.inf, self.observation_space["observation"].shape, np.float64),
            "achieved_goal": goal(), "desired_goal": goal()})
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)

    def reset(self, seed=None, options=None):
        gymnasium.Env.reset(self, seed=seed)
        return FetchEnv.reset(self, seed=seed, options=options)
