"""What a trained run leaves for viewers: TensorBoard scalars, a CSV, MCAP a viewer can place."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ablate.io import RunDir
from ablate.learn.telemetry import SIM_EPOCH_NS, read_telemetry
from ablate.learn.tensorboard import read_scalars
from ablate.learn.train import train_run
from ablate.spec.record import read_record
from tests.helpers import REPO
from tests.learn.helpers import smoke_runs

# the two smoke runs (module fixture) are trained once, in the process that runs every test here
pytestmark = pytest.mark.xdist_group("learn_telemetry")


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Both smoke runs of seed 1, trained: topology -> run dir (under <records>/critic_only/)."""
    runs = smoke_runs(tmp_path_factory.mktemp("records"))
    for run_dir in runs.values():
        train_run(run_dir)
    return runs


def test_tensorboard_holds_every_telemetry_key_for_every_iteration(
    trained: dict[str, Path],
) -> None:
    for run_dir in trained.values():
        messages = read_telemetry(RunDir(run_dir).telemetry)
        scalars = read_scalars(run_dir)
        assert set(scalars) == set(messages[0]), set(scalars) ^ set(messages[0])
        for key, points in scalars.items():
            assert [step for step, _ in points] == [m["iteration"] for m in messages], key
            want = np.array([m[key] for m in messages], dtype=np.float32)
            assert np.array_equal(np.array([v for _, v in points], dtype=np.float32), want), key


def test_tensorboard_on_the_sweep_dir_lists_each_run_under_its_arm(
    trained: dict[str, Path],
) -> None:
    from tensorboard.backend.event_processing.plugin_event_multiplexer import EventMultiplexer

    sweep_dir = next(iter(trained.values())).parent
    mux = EventMultiplexer().AddRunsFromDirectory(str(sweep_dir))
    mux.Reload()
    # what `tensorboard --logdir run_records/critic_only` shows: one run per run directory,
    # named by its run id, so runs sort (and filter) by arm
    assert sorted(mux.Runs()) == sorted(p.name for p in trained.values())
    for topology, run_dir in trained.items():
        assert run_dir.name.startswith(f"critic_only-{topology}-s1-")
        tags = {tag for kind in mux.Runs()[run_dir.name].values() for tag in kind or ()}
        assert "reward/loco" in tags, tags


def test_export_csv_holds_every_key_of_every_iteration_of_every_run(
    trained: dict[str, Path], tmp_path: Path
) -> None:
    import csv
    import subprocess
    import sys

    records = next(iter(trained.values())).parents[1]
    out = tmp_path / "t.csv"
    done = subprocess.run(
        [sys.executable, "-m", "ablate", "export", "csv", "critic_only"]
        + ["--records", str(records), "--out", str(out)],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert done.returncode == 0, done.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    # plan order: the sweep file's first value (unified) first
    assert [r["value"] for r in rows][:1] == ["unified"]
    for topology, run_dir in trained.items():
        messages = read_telemetry(RunDir(run_dir).telemetry)
        mine = [r for r in rows if r["run_id"] == run_dir.name]
        assert len(mine) == len(messages) and {r["value"] for r in mine} == {topology}
        for row, message in zip(mine, messages, strict=True):
            for key, value in message.items():
                assert float(row[key]) == value, key  # repr round-trips exactly


def _decoded(path: Path) -> list[tuple[dict[str, Any], dict[str, Any], int, int]]:
    """(schema, message, log_time, publish_time) of every message, decoded with ``mcap``."""
    from mcap.reader import make_reader

    out = []
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema is not None and schema.encoding == "jsonschema"
            assert channel.message_encoding == "json"
            out.append(
                (
                    json.loads(schema.data),
                    json.loads(message.data),  # strict JSON: a NaN token would not parse here
                    message.log_time,
                    message.publish_time,
                )
            )
    return out


def _strict_json(text: bytes) -> Any:
    def refuse(token: str) -> None:
        raise ValueError(f"{token} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_telemetry_mcap_validates_and_runs_on_the_simulation_clock(
    trained: dict[str, Path],
) -> None:
    import jsonschema

    for run_dir in trained.values():
        config = read_record(run_dir).config
        decoded = _decoded(RunDir(run_dir).telemetry)
        assert len(decoded) == config.budget.iterations
        for schema, message, log_time, publish_time in decoded:
            jsonschema.Draft202012Validator.check_schema(schema)
            jsonschema.validate(message, schema)
            assert set(message) == set(schema["properties"])
            seconds = (message["iteration"] + 1) * config.budget.rollout_steps
            seconds *= config.derived.policy_dt
            assert log_time == publish_time == SIM_EPOCH_NS + round(seconds * 1e9)
        with open(RunDir(run_dir).telemetry, "rb") as f:
            from mcap.reader import make_reader

            for _, _, m in make_reader(f).iter_messages():
                _strict_json(m.data)


@pytest.mark.slow
def test_eval_mcap_validates_every_message_and_places_each_step_in_time(
    trained: dict[str, Path],
) -> None:
    import jsonschema

    from ablate.evaluate.harness import evaluate_run

    run_dir = trained["per_branch"]
    evaluate_run(run_dir)
    config = read_record(run_dir).config
    protocol, dt = config.evaluation, config.derived.policy_dt
    decoded = _decoded(RunDir(run_dir).eval_mcap)
    assert len(decoded) == len(protocol.modes) * protocol.steps_per_mode * protocol.n_envs
    schema = decoded[0][0]
    jsonschema.Draft202012Validator.check_schema(schema)
    assert "env" in schema["properties"] and schema["additionalProperties"] is False
    # one validator for every message: jsonschema.validate checks the schema itself each call
    validator = jsonschema.Draft202012Validator(schema)
    for i, (_, message, log_time, publish_time) in enumerate(decoded):
        validator.validate(message)
        mode_index = protocol.modes.index(message["mode"])
        steps = mode_index * protocol.steps_per_mode + message["step"] + 1
        assert log_time == publish_time == SIM_EPOCH_NS + round(steps * dt * 1e9), i
    times = [t for _, _, t, _ in decoded]
    assert times == sorted(times)
    # the recording lasts the simulated time of the whole protocol, not microseconds
    span_s = (times[-1] - times[0]) / 1e9
    assert span_s == pytest.approx((len(protocol.modes) * protocol.steps_per_mode - 1) * dt)


def test_non_finite_values_are_refused_at_write_time_naming_the_iteration(tmp_path: Path) -> None:
    from ablate.evaluate.harness import _McapLog
    from ablate.learn.telemetry import TelemetryWriter

    with TelemetryWriter(tmp_path / "t.mcap") as writer:
        writer.write({"iteration": 0, "reward/loco": 1.0, "explained_variance/arm": None}, 0.5)
        for bad in (float("nan"), float("inf")):
            with pytest.raises(ValueError, match=r"iteration 1: reward/loco is (nan|inf)"):
                writer.write(
                    {"iteration": 1, "reward/loco": bad, "explained_variance/arm": 0.1}, 1.0
                )
        with pytest.raises(ValueError, match=r"iteration 2: reward/loco is None"):
            writer.write({"iteration": 2, "reward/loco": None, "explained_variance/arm": 0.1}, 1.5)
    assert [m["iteration"] for m in read_telemetry(tmp_path / "t.mcap")] == [0]
    row = {"mode": "standing", "env": 3, "step": 17, "ee_body": [float("nan"), 0.0, 0.0]}
    with pytest.raises(ValueError, match=r"standing step 17 env 3 holds NaN"):
        _McapLog().add(row, 0.1)


def test_reward_term_means_are_the_per_term_float_means_bit_for_bit() -> None:
    """The runner sums each branch's term means with one reduce per step; every value must
    be what a float(np.mean(row)) per term summed from 0.0 gives, bit for bit, a zero
    penalty (-0.0 once weighted) included."""
    import torch

    from ablate.learn.runner import build_runner
    from tests.sim.configs import make_config

    torch.set_num_threads(1)
    config = make_config(
        "humanoid",
        **{
            # not a power of two: a mean computed as sum x (1 / n) rounds otherwise
            "budget.n_envs": 5,
            "budget.rollout_steps": 6,
            "ppo.minibatch_size": 10,
            "budget.episode_length_s": 0.5,
            # no robot has fingers: 0 x a negative weight, -0.0 every step
            "rewards.arm.gripper": -1.0,
        },
    )
    runner = build_runner(config, seed=1)
    runner.reset()
    reference: dict[str, float] = {}

    def observe() -> None:
        for key, values in runner.task.report.reward_terms.items():
            reference[key] = reference.get(key, 0.0) + float(np.mean(values))

    stats = runner.collect_rollout(on_step=observe)
    expected = {k: v / 6 for k, v in sorted(reference.items())}
    assert list(stats.reward_terms) == list(expected)
    for key, value in expected.items():
        got = stats.reward_terms[key]
        assert got == value and np.signbit(got) == np.signbit(value), key
    assert np.signbit(runner.task.report.reward_terms["arm/gripper"]).all()
    assert stats.reward_terms["arm/gripper"] == 0.0
    assert not np.signbit(stats.reward_terms["arm/gripper"])
