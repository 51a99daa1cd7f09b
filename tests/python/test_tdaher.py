"""The Python module over the C++ core (`import tdaher`), against the `tdaher` command it mirrors.

Run by ctest (tests/python/CMakeLists.txt) with PYTHONPATH at the build tree's package and
TDAHER_BINARY, TDAHER_SOURCE_DIR set. Trains two small runs once (FetchReach; FetchPush with the
relay and layer norm), then checks the env against `tdaher rollout`, the policy against
`tdaher eval`'s own episodes, and `tdaher export --onnx` against the policy, recomputing the ONNX
graph from its initializers with NumPy.
"""

import csv
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import tdaher

BINARY = os.environ["TDAHER_BINARY"]
SOURCE = os.environ["TDAHER_SOURCE_DIR"]
SCRATCH = None
RUNS = {}


def tdaher_cli(*args):
    out = subprocess.run([BINARY, *args], capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise AssertionError(f"tdaher {' '.join(args)} exited {out.returncode}:\n{out.stdout}\n{out.stderr}")
    return out.stdout


def setUpModule():
    global SCRATCH
    SCRATCH = tempfile.mkdtemp(prefix="tdaher_python_")
    small = ["--set", "train.n_test_rollouts=5"]
    RUNS["reach"] = os.path.join(SCRATCH, "reach")
    tdaher_cli("train", "--config", f"{SOURCE}/config/fetch_reach.yaml", "--inproc", "--run-dir", RUNS["reach"],
               "--set", "train.epochs=5", *small)
    RUNS["push_relay"] = os.path.join(SCRATCH, "push_relay")
    tdaher_cli("train", "--config", f"{SOURCE}/config/fetch_push_fast.yaml", "--inproc", "--run-dir",
               RUNS["push_relay"], "--set", "train.epochs=1", "--set", "train.cycles_per_epoch=3",
               "--set", "train.batches_per_cycle=10", "--set", "ddpg.layer_norm=true", *small)


def tearDownModule():
    shutil.rmtree(SCRATCH, ignore_errors=True)


class EnvTest(unittest.TestCase):
    def test_goal_env_interface(self):
        env = tdaher.make("FetchPush")
        self.assertEqual(env.observation_space["observation"].shape, (25,))
        self.assertEqual(env.observation_space["desired_goal"].shape, (3,))
        self.assertEqual(env.action_space.shape, (4,))
        np.testing.assert_array_equal(env.action_space.low, -np.ones(4))
        np.testing.assert_array_equal(env.action_space.high, np.ones(4))
        obs, info = env.reset(seed=3)
        self.assertEqual(set(obs), {"observation", "achieved_goal", "desired_goal"})
        self.assertEqual(obs["observation"].shape, (25,))
        self.assertEqual(obs["observation"].dtype, np.float64)
        self.assertIn("is_success", info)
        self.assertTrue(env.observation_space.contains(obs))
        for t in range(50):
            a = env.action_space.sample()
            self.assertTrue(env.action_space.contains(a))
            obs, reward, terminated, truncated, info = env.step(a)
            self.assertFalse(terminated)
            self.assertEqual(truncated, t == 49)
            self.assertEqual(reward, env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
            self.assertEqual(info["is_success"], 1.0 if reward == 0.0 else 0.0)

    def test_reset_with_a_seed_repeats_the_episode(self):
        env, other = tdaher.make("FetchPickAndPlace"), tdaher.make("FetchPickAndPlace")
        first, _ = env.reset(seed=11)
        other.reset(seed=5)
        again, _ = other.reset(seed=11)
        for k in first:
            np.testing.assert_array_equal(first[k], again[k])
        unseeded, _ = env.reset()
        self.assertFalse(np.array_equal(unseeded["desired_goal"], first["desired_goal"]))

    def test_compute_reward_is_vectorised(self):
        for reward_type in ("sparse", "dense"):
            env = tdaher.make("FetchSlide", reward_type=reward_type)
            rng = np.random.default_rng(0)
            ag = rng.normal(1.0, 0.05, (2, 7, 3))
            g = rng.normal(1.0, 0.05, (2, 7, 3))
            r = env.compute_reward(ag, g, {})
            self.assertEqual(r.shape, (2, 7))
            d = np.linalg.norm(ag - g, axis=-1)
            np.testing.assert_allclose(r, -(d > 0.05).astype(float) if reward_type == "sparse" else -d)
            self.assertEqual(env.compute_reward(ag[0, 0], g[0, 0], {}), r[0, 0])
        with self.assertRaisesRegex(ValueError, r"achieved_goal must have shape \(\.\.\., 3\)"):
            env.compute_reward(np.zeros((4, 2)), np.zeros((4, 2)), {})

    def test_scripted_episodes_match_tdaher_rollout(self):
        for task in ("FetchReach", "FetchPush"):
            cli = json.loads(tdaher_cli("rollout", "--task", task, "--episodes", "10", "--seed", "4",
                                        "--policy", "scripted", "--json"))
            env, scripted = tdaher.make(task), tdaher.scripted_policy(task)
            successes, total = 0, 0.0
            for i in range(10):
                obs, _ = env.reset(seed=4 + i)
                scripted.reset()
                truncated = False
                while not truncated:
                    obs, reward, _, truncated, info = env.step(scripted(obs))
                    total += reward
                successes += info["is_success"]
            self.assertEqual(successes / 10, cli["success_rate"], task)
            self.assertAlmostEqual(total / 10, cli["mean_return"], places=9, msg=task)

    def test_envs_lists_what_the_cli_lists(self):
        self.assertEqual(tdaher.envs(), json.loads(tdaher_cli("envs", "--json")))

    def test_bad_input_raises_with_the_cpp_message(self):
        with self.assertRaisesRegex(ValueError, "unknown task 'FetchFly'; choose one of FetchReach"):
            tdaher.make("FetchFly")
        env = tdaher.make("FetchReach")
        env.reset(seed=0)
        with self.assertRaisesRegex(ValueError, "action must have 4 values"):
            env.step([0.0, 1.0])
        with self.assertRaisesRegex(RuntimeError, r"action\[1\] is not finite"):
            env.step([0.0, float("nan"), 0.0, 0.0])
        with self.assertRaisesRegex(ValueError, "reward_type"):
            tdaher.make("FetchReach", reward_type="shaped")


class PolicyTest(unittest.TestCase):
    def test_actions_equal_those_of_tdaher_eval(self):
        for name in ("reach", "push_relay"):
            policy = tdaher.load_policy(RUNS[name])
            rate, episodes = tdaher.evaluate(RUNS[name], episodes=4, return_episodes=True)
            self.assertEqual(len(episodes), 4)
            for ep in episodes:
                obs = {"observation": ep["observation"][:50], "desired_goal": ep["desired_goal"]}
                batched = policy(obs)
                self.assertEqual(batched.shape, (50, 4))
                np.testing.assert_allclose(batched, ep["action"], rtol=0, atol=1e-6, err_msg=name)
                single = policy({"observation": ep["observation"][7], "desired_goal": ep["desired_goal"][7]})
                self.assertEqual(single.shape, (4,))
                np.testing.assert_allclose(single, ep["action"][7], rtol=0, atol=1e-6)
            self.assertEqual(rate, np.mean([ep["is_success"] for ep in episodes]))

    def test_success_rate_is_that_of_tdaher_eval(self):
        cli = json.loads(tdaher_cli("eval", "--run-dir", RUNS["reach"], "--episodes", "20", "--json"))
        self.assertEqual(tdaher.evaluate(RUNS["reach"], episodes=20), cli["success_rate"])

    def test_a_trained_policy_runs_in_a_plain_loop(self):
        policy, env = tdaher.load_policy(RUNS["reach"]), tdaher.make(tdaher.load_policy(RUNS["reach"]).task)
        cli = json.loads(tdaher_cli("eval", "--run-dir", RUNS["reach"], "--episodes", "20", "--json"))
        successes = 0
        for seed in range(20):
            obs, _ = env.reset(seed=100 + seed)
            truncated = False
            while not truncated:
                obs, _, _, truncated, info = env.step(policy(obs))
            successes += info["is_success"]
        # other episodes than eval's, of the same policy: within what 20 episodes can tell apart
        self.assertLessEqual(abs(successes / 20 - cli["success_rate"]), 0.5)

    def test_a_checkpoint_file_loads_as_its_run(self):
        by_dir = tdaher.load_policy(RUNS["reach"])
        by_file = tdaher.load_policy(os.path.join(RUNS["reach"], "checkpoints", "learner.bin"))
        o = np.random.default_rng(1).normal(size=(5, 10)).astype(np.float32)
        g = np.random.default_rng(2).normal(1.0, 0.1, size=(5, 3)).astype(np.float32)
        np.testing.assert_array_equal(by_dir(o, g), by_file(o, g))
        self.assertEqual(by_file.task, "FetchReach")

    def test_broken_runs_raise_and_name_the_file(self):
        broken = os.path.join(SCRATCH, "broken")
        shutil.copytree(RUNS["reach"], broken)
        checkpoint = os.path.join(broken, "checkpoints", "learner.bin")
        with open(checkpoint, "r+b") as f:
            f.seek(100)
            f.write(b"\xff\xfe\xfd\xfc")
        with self.assertRaisesRegex(RuntimeError, "refusing the learner checkpoint " + checkpoint):
            tdaher.load_policy(broken)
        with self.assertRaisesRegex(RuntimeError, "no run or checkpoint at"):
            tdaher.load_policy(os.path.join(SCRATCH, "nowhere"))
        policy = tdaher.load_policy(RUNS["reach"])
        with self.assertRaisesRegex(ValueError, r"observation must have shape \(\.\.\., 10\)"):
            policy(np.zeros(9), np.zeros(3))
        with self.assertRaises(RuntimeError):
            tdaher.read_progress(os.path.join(SCRATCH, "nowhere"))


class ProgressTest(unittest.TestCase):
    def test_columns_are_progress_csv(self):
        columns = tdaher.read_progress(RUNS["reach"])
        with open(os.path.join(RUNS["reach"], "progress.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(list(columns), list(rows[0].keys()))
        self.assertEqual(len(columns["env_steps"]), len(rows))
        for name, values in columns.items():
            np.testing.assert_array_equal(values, [float(r[name]) for r in rows])
        self.assertEqual(columns["env_steps"][-1], 5000)


def onnx_reference(model, observation, desired_goal):
    """The graph evaluated node by node with NumPy, from its initializers alone."""
    from onnx import numpy_helper
    values = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    values["observation"], values["desired_goal"] = observation, desired_goal
    for node in model.graph.node:
        x = [values[i] for i in node.input]
        attrs = {a.name: a for a in node.attribute}
        op = node.op_type
        if op == "Clip":
            y = np.clip(x[0], x[1], x[2])
        elif op == "Sub":
            y = x[0] - x[1]
        elif op == "Div":
            y = x[0] / x[1]
        elif op == "Mul":
            y = x[0] * x[1]
        elif op == "Concat":
            y = np.concatenate(x, axis=attrs["axis"].i)
        elif op == "Gemm":
            self_check = attrs["transB"].i == 1 and "transA" not in attrs
            assert self_check, "only Gemm(A, B^T) + C is expected"
            y = x[0] @ x[1].T + x[2]
        elif op == "LayerNormalization":
            mean = x[0].mean(axis=-1, keepdims=True)
            var = ((x[0] - mean) ** 2).mean(axis=-1, keepdims=True)
            y = (x[0] - mean) / np.sqrt(var + attrs["epsilon"].f) * x[1] + x[2]
        elif op == "Relu":
            y = np.maximum(x[0], 0)
        elif op == "Tanh":
            y = np.tanh(x[0])
        else:
            raise AssertionError(f"unexpected op {op}")
        values[node.output[0]] = y.astype(np.float32)
    return values[model.graph.output[0].name]


class OnnxExportTest(unittest.TestCase):
    def test_the_graph_passes_the_checker_and_matches_the_policy(self):
        import onnx
        for name, obs_dim in (("reach", 10), ("push_relay", 25)):
            path = os.path.join(SCRATCH, name + ".onnx")
            out = tdaher_cli("export", "--run-dir", RUNS[name], "--onnx", path)
            self.assertIn("wrote " + path, out)
            model = onnx.load(path)
            onnx.checker.check_model(model, full_check=True)
            self.assertEqual([i.name for i in model.graph.input], ["observation", "desired_goal"])
            self.assertEqual([o.name for o in model.graph.output], ["action"])
            dims = [[d.dim_param or d.dim_value for d in i.type.tensor_type.shape.dim] for i in model.graph.input]
            self.assertEqual(dims, [["batch", obs_dim], ["batch", 3]])
            ops = {n.op_type for n in model.graph.node}
            self.assertEqual("LayerNormalization" in ops, name == "push_relay")

            policy = tdaher.load_policy(RUNS[name])
            _, episodes = tdaher.evaluate(RUNS[name], episodes=2, return_episodes=True)
            real = np.concatenate([ep["observation"][:50] for ep in episodes] * 10)[:1000]
            goals = np.concatenate([ep["desired_goal"] for ep in episodes] * 10)[:1000]
            rng = np.random.default_rng(7)
            o = (real + rng.normal(0, 0.05, real.shape)).astype(np.float32)
            o[::10] = rng.uniform(-300, 300, o[::10].shape)  # beyond clip_obs: the clipping is in the graph
            g = (goals + rng.normal(0, 0.1, goals.shape)).astype(np.float32)
            expected = policy(o, g)
            got = onnx_reference(model, o, g)
            self.assertEqual(got.shape, (1000, 4))
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-5, err_msg=name)
            self.assertGreater(np.abs(expected).max(), 0.01)  # a policy that acts, not zeros

    def test_a_missing_run_is_a_clear_error(self):
        out = subprocess.run([BINARY, "export", "--run-dir", os.path.join(SCRATCH, "nowhere"), "--onnx",
                              os.path.join(SCRATCH, "x.onnx")], capture_output=True, text=True)
        self.assertEqual(out.returncode, 1)
        self.assertIn("no run or checkpoint at", out.stderr)
        self.assertFalse(os.path.exists(os.path.join(SCRATCH, "x.onnx")))


@unittest.skipUnless(__import__("importlib").util.find_spec("gymnasium"), "gymnasium is not installed")
class GymnasiumTest(unittest.TestCase):
    def test_the_tasks_are_registered(self):
        import gymnasium
        env = gymnasium.make("tdaher/FetchPush")
        obs, info = env.reset(seed=0)
        self.assertEqual(obs["observation"].shape, (25,))
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        self.assertIn("is_success", info)


if __name__ == "__main__":
    unittest.main()
