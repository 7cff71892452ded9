"""The evaluation loop on the real protocol env: accounting agrees with the env, targets are matched."""

from __future__ import annotations

import numpy as np
import pytest

from ablate.evaluate.harness import candidate_targets, evaluate_mode
from ablate.rundir.protocol import protocol_hash
from ablate.spec.resolve import resolve
from ablate.spec.schema import EvalProtocol, RunSpec


@pytest.fixture(scope="module")
def config():
    # Supported, so the untrained robot stands and targets time out (and are counted);
    # few steps, to stay quick.
    spec = {
        "seed": 0,
        "budget": {"n_envs": 8},
        "ppo": {"minibatch_size": 64},
        "evaluation": {"steps_per_mode": 400, "support": 1.0},
    }
    return resolve(RunSpec.model_validate(spec))


def _policies(config):
    n_loco = config.derived.loco.action
    n = n_loco + config.derived.arm.action

    def still(obs):
        return np.zeros((obs["loco"].shape[0], n), np.float32)

    def arm_out(obs):
        a = still(obs)
        a[:, n_loco:] = 0.8
        return a

    return still, arm_out


@pytest.mark.slow
def test_accounting_agrees_with_the_env_and_is_deterministic(config):
    still, arm_out = _policies(config)
    r = evaluate_mode(config, arm_out, "walking")
    env = r["env_counters"]
    assert r["steps"] == 400 == env["env_steps"]
    assert r["validated"] == env["validated"]
    assert r["timeouts"] == env["timeouts"] and r["timeouts"] >= 2
    assert r["falls"] == env["falls"]
    # every target the env ended is counted, the open one is not
    assert r["targets"] + r["targets_cut_by_episode_end"] == env["targets"]
    rate_sum = (
        r["position_only_rate"] + r["timeout_rate"] + r["targets_ended_by_fall"] / r["targets"]
    )
    assert rate_sum == pytest.approx(1.0)
    assert r["arm_action_magnitude"] > 0
    assert r["velocity_tracking_error_xy_mps"] >= 0
    assert evaluate_mode(config, arm_out, "walking") == r


def test_every_policy_meets_the_same_target_sequence(config):
    still, arm_out = _policies(config)
    a = evaluate_mode(config, still, "standing")
    b = evaluate_mode(config, arm_out, "standing")
    assert a["target_sequence_sha256"] == b["target_sequence_sha256"]
    assert a["arm_action_magnitude"] != b["arm_action_magnitude"]
    other = config.model_copy(
        update={"evaluation": EvalProtocol(steps_per_mode=400, support=1.0, seed=7)}
    )
    c = evaluate_mode(other, still, "standing")
    assert c["target_sequence_sha256"] != a["target_sequence_sha256"]
    assert protocol_hash(other.evaluation) != protocol_hash(config.evaluation)


def test_spawned_targets_are_the_candidates(config):
    """The env's targets are the candidate sequence, pushed only where one lies too near the hand."""
    from ablate.sim.batch_env import LocoManipBatchEnv

    env = LocoManipBatchEnv(config, seed=config.evaluation.seed, protocol_mode="standing")
    cand = candidate_targets(env, 50)
    still, _ = _policies(config)
    obs = env.reset()
    spawned, ee = [env.target_body[0].copy()], [env.ee_at_spawn[0].copy()]
    for _ in range(400):
        before = env.target_body[0].copy()
        obs, *_ = env.step(still(obs))
        if not np.array_equal(env.target_body[0], before):
            spawned.append(env.target_body[0].copy())
            ee.append(env.ee_at_spawn[0].copy())
    assert len(spawned) >= 3
    for i, (t, e) in enumerate(zip(spawned, ee, strict=True)):
        c = cand[i]
        if np.linalg.norm(c - e) >= config.evaluation.min_target_distance:
            np.testing.assert_array_equal(t, c)
        else:
            assert np.linalg.norm(t - e) == pytest.approx(config.evaluation.min_target_distance)
    env.close()


def test_eval_refuses_runs_without_a_policy(tmp_path):
    from ablate.errors import UserError
    from ablate.evaluate.harness import evaluate_run
    from tests.report.helpers import make_run

    planned = make_run(tmp_path, "unified", 0, state="planned", evaluated=False, telemetry=False)
    with pytest.raises(UserError, match="run is planned, not done; train it first"):
        evaluate_run(planned.path)
    done = make_run(tmp_path, "unified", 1, evaluated=False, telemetry=False)
    done.final_checkpoint.unlink()  # marked done, its policy gone: not done
    with pytest.raises(UserError, match="final.safetensors: is missing"):
        evaluate_run(done.path)
    assert not done.eval_json.exists()


def test_g1_protocol_evaluation_accounts_like_the_env(g1_mjcf):
    spec = {
        "seed": 0,
        "robot": {"name": "unitree_g1_23dof", "mjcf": str(g1_mjcf)},
        "budget": {"n_envs": 8},
        "ppo": {"minibatch_size": 64},
        "evaluation": {"steps_per_mode": 160, "support": 1.0},
    }
    config = resolve(RunSpec.model_validate(spec))
    _, arm_out = _policies(config)
    r = evaluate_mode(config, arm_out, "standing")
    env = r["env_counters"]
    assert r["steps"] == 160 and r["timeouts"] == env["timeouts"] and r["falls"] == env["falls"]
    assert r["targets"] + r["targets_cut_by_episode_end"] == env["targets"] >= 1


@pytest.mark.slow
def test_cli_eval_runs_the_modes_the_record_names(tmp_path):
    """`ablate eval RUN` evaluates `evaluation.modes` (here standing only); `--mode` overrides."""
    import json
    import os
    import subprocess
    import sys

    from tests.helpers import REPO

    spec = tmp_path / "standing_only.yaml"
    spec.write_text(
        "seed: 0\n"
        "budget: {n_envs: 8, rollout_steps: 16, iterations: 2, checkpoint_every: 2}\n"
        "ppo: {minibatch_size: 64, epochs: 1}\n"
        "evaluation: {modes: [standing], steps_per_mode: 40}\n"
    )
    run = tmp_path / "run"

    def ablate(*args):
        res = subprocess.run(
            [sys.executable, "-m", "ablate", *args],
            capture_output=True,
            text=True,
            cwd=REPO,
            env={**os.environ},
            timeout=300,
        )
        assert res.returncode == 0, res.stderr
        return json.loads((run / "eval.json").read_text()) if args[0] == "eval" else None

    ablate("train", str(spec), "--out", str(run))
    out = ablate("eval", str(run))
    assert out["modes"] == ["standing"] and "walking" not in out
    # both name the platform their bits are (another process on this machine: the same line)
    from ablate.io import RunDir
    from ablate.numerics import numerics_platform

    assert RunDir(run).read_status_lenient().numerics == numerics_platform()
    assert out["numerics"] == numerics_platform()
    # evaluated and verified under the record's protocol: a second eval keeps it, says so
    first = (run / "eval.json").read_bytes()
    again = subprocess.run(
        [sys.executable, "-m", "ablate", "eval", str(run)],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )  # fmt: skip
    assert again.returncode == 0 and "(verified, not recomputed)" in again.stdout, again.stderr
    assert (run / "eval.json").read_bytes() == first
    # an eval.json edited by hand does not verify: evaluated again, the same bytes as before
    edited = json.loads(first)
    edited["standing"]["falls"] += 1
    (run / "eval.json").write_text(json.dumps(edited))
    assert ablate("eval", str(run)) == out
    assert (run / "eval.json").read_bytes() == first
    out = ablate("eval", str(run), "--mode", "both")
    assert out["modes"] == ["standing", "walking"] and out["walking"]["steps"] == 40
