"""train_run end to end on the real env: files, determinism, failure handling, transfer."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch as th
from safetensors.torch import load_file

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.learn.checkpoint import branch_keys
from ablate.learn.policy import load_policy
from ablate.learn.runner import build_runner
from ablate.learn.telemetry import NONDETERMINISTIC_KEYS, read_telemetry
from ablate.learn.train import TrainingFailed, train_run
from ablate.spec.record import make_record, read_record, write_record
from tests.learn.helpers import g1_sets, smoke_runs


def _values(run_dir: Path) -> list[dict[str, float]]:
    return [
        {k: v for k, v in m.items() if k not in NONDETERMINISTIC_KEYS}
        for m in read_telemetry(RunDir(run_dir).telemetry)
    ]


def _check_done(run_dir: Path) -> None:
    run = RunDir(run_dir)
    status = json.loads(run.status.read_text())
    assert status["state"] == "done", status
    config = read_record(run_dir).config
    assert status["iteration"] == config.budget.iterations
    msgs = read_telemetry(run.telemetry)
    assert [m["iteration"] for m in msgs] == list(range(config.budget.iterations))
    for key in (
        "reward/loco",
        "reward/arm",
        "approx_kl",
        "entropy",
        "action_std",
        "falls_per_1k_steps",
    ):
        assert key in msgs[0]
    assert any(k.startswith("reward_terms/loco/") for k in msgs[0])
    assert run.final_checkpoint.is_file()
    policy = load_policy(run_dir)
    algo_obs = {
        "loco": th.zeros(3, config.derived.loco.obs).numpy(),
        "arm": th.zeros(3, config.derived.arm.obs).numpy(),
    }
    actions = policy(algo_obs)
    assert actions.shape == (3, config.derived.loco.action + config.derived.arm.action)
    assert (policy(algo_obs) == actions).all()  # deterministic


def test_smoke_training_humanoid_both_topologies(tmp_path: Path) -> None:
    runs = smoke_runs(tmp_path)
    for topology, run_dir in runs.items():
        train_run(run_dir)
        _check_done(run_dir)
        keys = read_telemetry(RunDir(run_dir).telemetry)[0]
        critics = ["unified"] if topology == "unified" else ["loco", "arm"]
        assert sorted(
            k[len("value_loss/") :] for k in keys if k.startswith("value_loss/")
        ) == sorted(critics)
    # init_weights.json at start; diff of the trained pair says which shared modules started identical
    init = {t: json.loads(RunDir(d).init_weights.read_text()) for t, d in runs.items()}
    assert set(init["unified"]["modules"]) == {
        "actor.loco",
        "actor.arm",
        "critic.trunk.unified",
        "critic.head.unified",
    }
    from ablate.spec.diff import compare_init_weights, diff_records

    w = compare_init_weights(runs["unified"], runs["per_branch"])
    assert w is not None and set(w.identical) == {"actor.loco", "actor.arm"} and not w.different
    assert set(w.only_a) == {"critic.trunk.unified", "critic.head.unified"}
    result = diff_records(read_record(runs["unified"]), read_record(runs["per_branch"]))
    assert result.comparable


def test_smoke_training_g1(tmp_path: Path, g1_mjcf: Path) -> None:
    runs = smoke_runs(tmp_path, *g1_sets())
    train_run(runs["per_branch"])
    _check_done(runs["per_branch"])


@pytest.mark.parametrize("sim_threads_b", [1, 2], ids=["same-threads", "1-vs-2-physics-threads"])
@pytest.mark.slow
def test_rerun_is_bit_identical(tmp_path: Path, sim_threads_b: int) -> None:
    a = smoke_runs(tmp_path / "a")["per_branch"]
    b = smoke_runs(tmp_path / "b")["per_branch"]
    train_run(a, sim_threads=1)
    train_run(b, sim_threads=sim_threads_b)
    for name in ("final.safetensors", *(p.name for p in RunDir(a).checkpoints.iterdir())):
        assert (RunDir(a).checkpoints / name).read_bytes() == (
            RunDir(b).checkpoints / name
        ).read_bytes()
    assert _values(a) == _values(b)


def test_arms_of_one_seed_start_from_the_same_env_states(tmp_path: Path) -> None:
    runs = smoke_runs(tmp_path)
    first = {}
    for topology, run_dir in runs.items():
        first[topology] = build_runner(read_record(run_dir).config, seed=1).reset()
    for key in ("loco", "arm"):
        assert (first["unified"][key] == first["per_branch"][key]).all()


def test_unseeded_record_is_refused(tmp_path: Path) -> None:
    run_dir = smoke_runs(tmp_path)["unified"]
    record = read_record(run_dir)
    unseeded = make_record(record.config.model_copy(update={"seed": None}))
    write_record(tmp_path / "unseeded", unseeded)
    with pytest.raises(UserError, match="seed"):
        train_run(tmp_path / "unseeded")


def test_divergence_fails_naming_the_iteration_and_keeps_files(tmp_path: Path) -> None:
    run_dir = smoke_runs(tmp_path, "optimizer.learning_rate=1e30", "optimizer.schedule=constant")[
        "unified"
    ]
    with pytest.raises(TrainingFailed, match="iteration 0"):
        train_run(run_dir)
    run = RunDir(run_dir)
    status = json.loads(run.status.read_text())
    assert status["state"] == "failed"
    assert status["reason"] == "non-finite loss or parameters at iteration 0"
    assert run.traceback.is_file()
    read_telemetry(run.telemetry)  # finished and readable, even if empty
    assert run.record.is_file()


def test_frozen_branch_keeps_its_bytes(tmp_path: Path) -> None:
    parent = smoke_runs(tmp_path / "parent")["per_branch"]
    train_run(parent)
    parent_ckpt = RunDir(parent).final_checkpoint
    child = smoke_runs(
        tmp_path / "child",
        f'transfer=[{{"branch": "loco", "checkpoint": "{parent_ckpt}", "frozen": true}}]',
    )["per_branch"]
    config = read_record(child).config
    assert config.transfer[0].checkpoint_sha256 is not None
    train_run(child)
    before = load_file(str(parent_ckpt))
    after = load_file(str(RunDir(child).final_checkpoint))
    frozen = branch_keys(before, "loco")
    assert frozen and all(th.equal(after[k], v) for k, v in frozen.items())
    arm = branch_keys(before, "arm")
    assert any(not th.equal(after[k], v) for k, v in arm.items())


def test_tampered_parent_checkpoint_is_refused(tmp_path: Path) -> None:
    parent = smoke_runs(tmp_path / "parent")["per_branch"]
    train_run(parent)
    ckpt = RunDir(parent).final_checkpoint
    child = smoke_runs(
        tmp_path / "child",
        f'transfer=[{{"branch": "loco", "checkpoint": "{ckpt}", "frozen": true}}]',
    )["per_branch"]
    ckpt.write_bytes(ckpt.read_bytes() + b" ")
    before = sorted(p.name for p in child.iterdir())
    with pytest.raises(UserError, match="sha256"):
        train_run(child)
    assert sorted(p.name for p in child.iterdir()) == before  # nothing written
