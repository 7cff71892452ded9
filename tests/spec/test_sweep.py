"""Sweeps: loading, every bad input, planning (single variable), materialising idempotently."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.spec.record import read_record, run_id_for
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.spec.helpers import SMALL_SWEEP, SWEEPS, write


def sweep_file(tmp_path: Path, text: str = SMALL_SWEEP) -> Path:
    return write(tmp_path / "s.yaml", text)


def test_plan_is_values_times_seeds(tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(sweep_file(tmp_path)))
    assert [(r.value, r.seed) for r in plan.runs] == [
        ("unified", 1),
        ("unified", 2),
        ("per_branch", 1),
        ("per_branch", 2),
    ]
    assert plan.varied == "critic.topology" and plan.values == ("unified", "per_branch")
    for r in plan.runs:
        assert re.fullmatch(rf"tiny-{r.value}-s{r.seed}-[0-9a-f]{{8}}", r.run_id)
        assert r.run_id.endswith(r.config_hash[:8]) and r.record.config.seed == r.seed
        assert r.record.run is not None and r.record.run.varied is not None
        assert r.record.run.varied.path == "critic.topology"
    assert plan.total_env_steps == 4 * (4 * 8 * 2)
    assert plan.held_constant > 300
    # same seed: only the varied field and what resolution derives from it
    differing = plan.differing["1"]
    assert differing[0] == "critic.topology"
    assert all(p.startswith("derived.") for p in differing[1:])
    for implied in (
        "derived.arm.critic_params",
        "derived.loco.critic_params",
        "derived.n_critics",
        "derived.unified_critic_params",
        "derived.learner.network",
        "derived.learner.credit",
    ):
        assert implied in differing


def test_overrides_seeds_budget_and_set(tmp_path: Path) -> None:
    sweep = load_sweep(sweep_file(tmp_path))
    plan = plan_sweep(sweep, seeds=3, budget="smoke", sets=["ppo.gamma=0.98", "rewards.loco.vx=3"])
    assert plan.seeds == (1, 2, 3) and len(plan.runs) == 6
    c = plan.runs[0].record.config
    assert c.budget.iterations == 1 and c.ppo.gamma == 0.98 and c.rewards.loco["vx"] == 3.0
    assert c.rewards.loco["vy"] == 1.5  # a --set on one term keeps the others
    assert plan_sweep(sweep).runs[0].run_id != plan.runs[0].run_id


def test_extends_a_spec_file(tmp_path: Path) -> None:
    write(
        tmp_path / "specs" / "base.yaml",
        "ppo: {gamma: 0.97}\nbudget: {n_envs: 4, rollout_steps: 8}\n",
    )
    path = write(
        tmp_path / "sweeps" / "x.yaml",
        "name: x\nextends: ../specs/base.yaml\nbase: {ppo: {minibatch_size: 16}}\n"
        "vary: {ppo.clip_range: [0.1, 0.2]}\nseeds: [5]\n",
    )
    plan = plan_sweep(load_sweep(path))
    c = plan.runs[0].record.config
    assert c.ppo.gamma == 0.97 and c.ppo.minibatch_size == 16 and c.seed == 5
    assert [r.run_id.split("-")[1] for r in plan.runs] == ["0.1", "0.2"]


BAD = [
    ("name: t\nvary: {}\nseeds: 1\n", r"s\.yaml: vary: must name exactly one field path, got 0"),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99], ppo.clip_range: [0.1, 0.2]}\nseeds: 1\n",
        r"vary: must name exactly one field path, got 2 \(ppo\.gamma, ppo\.clip_range\)",
    ),
    (
        "name: t\nvary: {ppo.gama: [0.9, 0.99]}\nseeds: 1\n",
        r"vary\.ppo\.gama\[0\]: field 'ppo\.gama' does not exist; allowed under 'ppo'",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9]}\nseeds: 1\n",
        r"vary\.ppo\.gamma: needs two or more distinct values, got 1",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.90]}\nseeds: 1\n",
        r"vary\.ppo\.gamma: values \[0\] and \[1\] are the same",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 1.5]}\nseeds: 1\n",
        r"vary\.ppo\.gamma\[1\]: input should be less than or equal to 1",
    ),
    ("name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: []\n", r"seeds: is empty"),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: [1, 2, 1]\n",
        r"seeds\[2\]: seed 1 is given twice",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 0\n",
        r"seeds: a seed count must be 1 to 1000",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: [-1]\n",
        r"seeds: input should be|seeds\[0\]: seed -1 is out of range",
    ),
    ("name: t\nvary: {ppo.gamma: [0.9, 0.99]}\n", r"seeds: field required"),
    (
        "name: t\nbase: {robot: {name: atlas}}\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\n",
        r"base\.robot\.name: input should be 'humanoid' or 'unitree_g1_23dof', got 'atlas'",
    ),
    ("name: t\nvary: {seed: [1, 2]}\nseeds: 1\n", r"vary\.seed: the seed is not a field to vary"),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\nbudgets: {smoke: {budget.n_env: 1}}\n",
        r"budgets\.smoke\.budget\.n_env: field 'budget\.n_env' does not exist",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\nbudgets: {smoke: {budget.n_envs: 0}}\n",
        r"budgets\.smoke\.budget\.n_envs: input should be greater than 0",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\nbudgets: {smoke: {ppo.gamma: 0.9}}\n",
        r"budgets\.smoke\.ppo\.gamma: overrides the varied field",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\ndefault_budget: smoke\n",
        r"default_budget: no budget named 'smoke'",
    ),
    (
        "name: 'a b'\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\n",
        r"name: string should match pattern",
    ),
    (
        "name: t\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\nextra: 1\n",
        r"extra: unknown field 'extra'; allowed: name, description, extends",
    ),
    (
        "name: t\nextends: nope.yaml\nvary: {ppo.gamma: [0.9, 0.99]}\nseeds: 1\n",
        r"nope\.yaml: no such run-spec YAML file",
    ),
    (
        "name: t\nvary: {'curriculum.levels[3].pos_threshold': [0.1, 0.2]}\nseeds: 1\n",
        r"'curriculum\.levels' is null, not a mapping|is not a list",
    ),
]


@pytest.mark.parametrize(("text", "expected"), BAD)
def test_bad_sweeps_are_one_line(tmp_path: Path, text: str, expected: str) -> None:
    with pytest.raises(UserError) as exc:
        load_sweep(sweep_file(tmp_path, text))
    message = str(exc.value)
    assert "\n" not in message and re.search(expected, message), message


def test_a_run_spec_is_not_a_sweep_and_vice_versa() -> None:
    from ablate.spec.diff import load_comparable

    with pytest.raises(UserError, match=r"s6s\.yaml: is a run spec, not a sweep"):
        load_sweep(SWEEPS / "paper" / "s6s.yaml")
    with pytest.raises(UserError, match=r"critic_only\.yaml: is a sweep, not a run spec"):
        load_comparable(str(SWEEPS / "critic_only.yaml"), records_dir=Path("run_records"))


def test_bad_overrides_at_plan_time(tmp_path: Path) -> None:
    sweep = load_sweep(sweep_file(tmp_path))
    with pytest.raises(UserError, match=r"--set: ppo\.gama: field 'ppo\.gama' does not exist"):
        plan_sweep(sweep, sets=["ppo.gama=1"])
    with pytest.raises(
        UserError, match=r"--set: ppo\.gamma: input should be less than or equal to 1"
    ):
        plan_sweep(sweep, sets=["ppo.gamma=2"])
    with pytest.raises(UserError, match=r"--set: 'ppo\.gamma' is not PATH=VALUE"):
        plan_sweep(sweep, sets=["ppo.gamma"])
    with pytest.raises(UserError, match=r"--set: critic\.topology: is the varied field"):
        plan_sweep(sweep, sets=["critic.topology=unified"])
    with pytest.raises(UserError, match=r"--budget: no budget named 'big'.*allowed: smoke"):
        plan_sweep(sweep, budget="big")
    with pytest.raises(UserError, match=r"--seeds: must be 1 to 1000"):
        plan_sweep(sweep, seeds=0)
    with pytest.raises(UserError, match=r"rewards\.loco\.speed: unknown loco reward term"):
        plan_sweep(sweep, sets=["rewards.loco.speed=1.0"])


def test_joint_not_in_mjcf_names_the_sweep_file(tmp_path: Path) -> None:
    text = SMALL_SWEEP.replace("base:\n", "base:\n  robot: {arm_joints: [right_wrist]}\n")
    with pytest.raises(
        UserError, match=r"s\.yaml: robot\.arm_joints\[0\]: 'right_wrist' is not a hinge joint"
    ):
        plan_sweep(load_sweep(sweep_file(tmp_path, text)))


def test_materialize_is_idempotent(tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(sweep_file(tmp_path)))
    records = tmp_path / "records"
    dirs = materialize(plan, records)
    assert [d.name for d in dirs] == [r.run_id for r in plan.runs]
    for d, r in zip(dirs, plan.runs, strict=True):
        assert read_record(d) == r.record
        assert RunDir(d).read_status_lenient().state == "planned"
    snapshot = {p: p.read_bytes() for p in records.rglob("*") if p.is_file()}
    # a second plan (new provenance time) materialised again changes no byte
    materialize(plan_sweep(load_sweep(sweep_file(tmp_path))), records)
    assert {p: p.read_bytes() for p in records.rglob("*") if p.is_file()} == snapshot


def test_materialize_never_touches_a_started_run(tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(sweep_file(tmp_path)))
    records = tmp_path / "records"
    first = RunDir(records / "tiny" / plan.runs[0].run_id)
    first.write_status("running", iteration=1)
    before = first.status.read_bytes()
    materialize(plan, records)
    assert first.status.read_bytes() == before and not first.record.exists()
    assert RunDir(records / "tiny" / plan.runs[1].run_id).record.exists()


def test_run_id_values_are_filename_safe() -> None:
    assert run_id_for("s", [256, 256], 1, "ab" * 32) == "s-256_256-s1-abababab"
    assert run_id_for("s", 0.0003, 2, "cd" * 32) == "s-0.0003-s2-cdcdcdcd"
    assert run_id_for("s", None, 3, "ef" * 32) == "s-null-s3-efefefef"


def test_shipped_critic_only_sweep() -> None:
    sweep = load_sweep(SWEEPS / "critic_only.yaml")
    assert sweep.varied == "critic.topology" and sweep.seeds == tuple(range(1, 9))
    assert sweep.base["robot"]["name"] == "humanoid"
    assert sweep.analysis.primary == ("standing.validated_reach_rate",)
    assert sweep.analysis.baseline == "unified"
    sequential = sweep.analysis.sequential
    assert sequential is not None and sequential.looks[-1] == len(sweep.seeds)
    smoke = plan_sweep(sweep, budget="smoke")
    assert len(smoke.runs) == 16  # planned to the last look; the looks train what they need
    c = smoke.runs[0].record.config
    assert c.budget.n_envs * c.budget.rollout_steps * c.budget.iterations <= 512
    assert set(sweep.budgets) >= {"smoke", "quick"}


SCALARS = {
    "ppo.gamma": st.floats(min_value=0.5, max_value=1.0, exclude_min=True),
    "ppo.clip_range": st.floats(min_value=0.01, max_value=1.0),
    "optimizer.learning_rate": st.floats(min_value=1e-6, max_value=1e-2),
    "rewards.loco.vx": st.floats(min_value=-10, max_value=10),
    "budget.iterations": st.integers(min_value=1, max_value=10**6),
    "optimizer.split": st.sampled_from(["shared", "per_branch"]),
    "ppo.ratio": st.sampled_from(["joint", "per_branch"]),
}


@settings(max_examples=15, deadline=None)
@given(data=st.data(), path=st.sampled_from(sorted(SCALARS)))
@pytest.mark.slow
def test_same_seed_runs_differ_in_the_varied_field_only(
    tmp_path_factory: pytest.TempPathFactory, data: st.DataObject, path: str
) -> None:
    values = data.draw(st.lists(SCALARS[path], min_size=2, max_size=3, unique=True))
    text = (
        "name: prop\nbase: {budget: {n_envs: 4, rollout_steps: 8}, ppo: {minibatch_size: 16}}\n"
        f"vary: {{{path}: {values!r}}}\nseeds: 2\n"
    )
    plan = plan_sweep(load_sweep(write(tmp_path_factory.mktemp("p") / "s.yaml", text)))
    assert len(plan.runs) == 2 * len(values)
    for differing in plan.differing.values():
        assert [p for p in differing if not p.startswith("derived.")] == [path]
    assert len({r.run_id for r in plan.runs}) == len(plan.runs)
