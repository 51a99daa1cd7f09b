"""TDAHER from Python: the Fetch tasks, trained policies and run folders of the C++ core.

    import tdaher
    env = tdaher.make("FetchPush")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    policy = tdaher.load_policy("runs/FetchPush-seed0")   # a run dir or a learner checkpoint
    action = policy(obs)                                   # as `tdaher eval` acts
    progress = tdaher.read_progress("runs/FetchPush-seed0")  # {"env_steps": array, ...}

The env follows Gymnasium's goal-env interface (reset(seed, options) -> (obs, info); step ->
(obs, reward, terminated, truncated, info) with info["is_success"]; vectorised compute_reward)
without depending on Gymnasium; where gymnasium is importable the four tasks are also registered
with it as "tdaher/FetchReach", ... Everything runs in the same C++ libraries as the `tdaher`
command: `reset(seed=s)` gives the episode `tdaher rollout --seed s` starts with.
"""

import secrets

import numpy as np

from . import _core

__all__ = ["Box", "Dict", "FetchEnv", "Policy", "envs", "evaluate", "load_policy", "make", "read_progress",
           "scripted_policy"]

MAX_EPISODE_STEPS = 50


class Box:
    """A box of shape `shape` between `low` and `high` (gymnasium.spaces.Box's attributes)."""

    def __init__(self, low, high, shape, dtype=np.float64, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        """Uniform in a bounded box; normal where a bound is infinite (as Gymnasium does)."""
        bounded = np.isfinite(self.low) & np.isfinite(self.high)
        out = self._rng.standard_normal(self.shape)
        u = self._rng.uniform(np.where(bounded, self.low, 0), np.where(bounded, self.high, 1), self.shape)
        return np.where(bounded, u, out).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Dict:
    """Named sub-spaces (gymnasium.spaces.Dict's `spaces`, indexing and sample())."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(
            s.contains(x[k]) for k, s in self.spaces.items())

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {s}" for k, s in self.spaces.items()) + ")"


class FetchEnv:
    """One Fetch task with Gymnasium's goal-env interface (gymnasium_robotics' Fetch*-v4 semantics).

    An episode is 50 steps: step 50 returns truncated=True; terminated is always False (the tasks
    never end early). Observations are float64 arrays; actions are clipped to [-1, 1].
    """

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, task, reward_type="sparse"):
        if reward_type not in ("sparse", "dense"):
            raise ValueError(f"reward_type must be 'sparse' or 'dense', got {reward_type!r}")
        self.task = task
        self.reward_type = reward_type
        self._env = _core.Env(task, reward_type == "dense")
        obs_dim = next(t["obs_dim"] for t in _core.tasks() if t["name"] == task)
        goal = Box(-np.inf, np.inf, (3,))
        self.observation_space = Dict({"observation": Box(-np.inf, np.inf, (obs_dim,)), "achieved_goal": goal,
                                       "desired_goal": Box(-np.inf, np.inf, (3,))})
        self.action_space = Box(-1.0, 1.0, (4,), np.float32)
        self.max_episode_steps = MAX_EPISODE_STEPS
        self._seeded = False

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None, options=None):
        """Starts an episode; `seed` reproduces it (the C++ env's reset(seed)). Without a seed the
        env's stream goes on, from a random seed at the first reset."""
        if seed is None and not self._seeded:
            seed = secrets.randbits(63)
        if seed is not None:
            seed = int(seed)
            if seed < 0:
                raise ValueError(f"seed must be a non-negative integer, got {seed}")
            self._seeded = True
        obs = self._env.reset(seed)
        return obs, {"is_success": 0.0}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.shape != (4,):
            raise ValueError(f"action must have 4 values, got {action.size}")
        obs, reward, success = self._env.step(action)
        truncated = self._env.episode_step >= MAX_EPISODE_STEPS
        return obs, float(reward), False, truncated, {"is_success": float(success)}

    def compute_reward(self, achieved_goal, desired_goal, info=None):
        """Rewards of goals of shape (..., 3): -(d > 0.05) (sparse) or -d (dense), of shape (...)."""
        r = self._env.compute_reward(np.asarray(achieved_goal, dtype=np.float64),
                                     np.asarray(desired_goal, dtype=np.float64))
        return r if r.ndim else float(r)

    def render(self):
        raise NotImplementedError("render with `tdaher render` (an MP4 of test episodes)")

    def close(self):
        pass

    def __repr__(self):
        return f"<tdaher.FetchEnv {self.task} ({self.reward_type})>"


def make(task, reward_type="sparse"):
    """The task's env: "FetchReach", "FetchPush", "FetchSlide" or "FetchPickAndPlace"."""
    return FetchEnv(task, reward_type)


def envs():
    """The tasks with their sizes, as `tdaher envs --json` lists them."""
    return _core.tasks()


class Policy:
    """A run's deterministic policy: call it with an obs dict (or with observation and desired_goal
    arrays), single (obs_dim,) or batched (..., obs_dim); returns float32 actions (..., 4), the
    actions `tdaher eval` takes."""

    def __init__(self, path):
        self._policy = _core.Policy(str(path))
        self.task = self._policy.task
        self.obs_dim = self._policy.obs_dim
        self.relay = self._policy.relay
        self.run_dir = self._policy.run_dir
        self.checkpoint = self._policy.checkpoint

    def __call__(self, obs, desired_goal=None):
        if desired_goal is None:
            if not isinstance(obs, dict):
                raise TypeError("give an obs dict with 'observation' and 'desired_goal', or both arrays")
            obs, desired_goal = obs["observation"], obs["desired_goal"]
        return self._policy.act(np.asarray(obs, dtype=np.float32), np.asarray(desired_goal, dtype=np.float32))

    def __repr__(self):
        return f"<tdaher.Policy {self.task} from {self.checkpoint}>"


def load_policy(run_dir_or_checkpoint):
    """The policy of a run dir (DIR/checkpoints/learner.bin) or of one of its checkpoint files."""
    return Policy(run_dir_or_checkpoint)


def scripted_policy(task):
    """The hand-written controller of `tdaher rollout --policy scripted`: call it with an obs dict;
    reset() it at each episode's start."""
    return _Scripted(task)


class _Scripted:
    def __init__(self, task):
        self._scripted = _core.Scripted(task)

    def reset(self):
        self._scripted.reset()

    def __call__(self, obs):
        return self._scripted.act(np.asarray(obs["observation"], dtype=np.float64),
                                  np.asarray(obs["achieved_goal"], dtype=np.float64),
                                  np.asarray(obs["desired_goal"], dtype=np.float64))


def evaluate(run_dir, episodes=100, return_episodes=False):
    """`tdaher eval`: the test success rate of the run's checkpoint over `episodes` deterministic
    episodes; with return_episodes, also a list of them (observation, achieved_goal,
    desired_goal, action arrays as float32, is_success, return)."""
    rate, eps = _core.evaluate(str(run_dir), int(episodes), bool(return_episodes))
    return (rate, eps) if return_episodes else rate


def read_progress(run_dir_or_csv):
    """progress.csv of a run dir (or a CSV file of its format) as {column: float64 array}."""
    return _core.read_progress(str(run_dir_or_csv))


def _register_with_gymnasium():
    try:
        import gymnasium
    except ImportError:
        return
    for t in _core.tasks():
        env_id = "tdaher/" + t["name"]
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="tdaher._gymnasium:GymnasiumFetchEnv",
                               kwargs={"task": t["name"]}, max_episode_steps=MAX_EPISODE_STEPS)


_register_with_gymnasium()
