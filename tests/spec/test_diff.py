"""diff: symmetry, the refusal rule, --ignore, inputs of every kind, and the paper's two runs (golden)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ablate.errors import UserError
from ablate.spec.diff import confounds, diff_records, load_comparable
from ablate.spec.paths import ABSENT
from ablate.spec.record import make_record, provenance, write_record
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.spec.helpers import SMALL_SWEEP, SWEEPS, write

PROV = provenance()


def rec(**data: object):  # noqa: ANN201
    return make_record(resolve(RunSpec.model_validate(data)), prov=PROV)


BASE = rec(seed=1)

CHANGES = [
    {"ppo": {"gamma": 0.98}},
    {"ppo": {"clip_range": 0.1}},
    {"critic": {"topology": "unified"}},
    {"optimizer": {"split": "shared"}},
    {"seed": 2},
    {"budget": {"iterations": 10}},
    {"actions": {"arm": {"extra_unapplied": 2}}},
]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.sampled_from(range(len(CHANGES))), min_size=0, max_size=4, unique=True))
def test_diff_is_symmetric_and_counts_fields(picks: list[int]) -> None:
    data: dict = {"seed": 1}
    for i in picks:
        for k, v in CHANGES[i].items():
            data[k] = {**data.get(k, {}), **v} if isinstance(v, dict) else v
    other = rec(**data)
    ab, ba = diff_records(BASE, other), diff_records(other, BASE)
    assert [(d.path, d.a, d.b) for d in ab.differences] == [
        (d.path, d.b, d.a) for d in ba.differences
    ]
    assert len(ab.differences) == len(picks)
    assert ab.comparable == ba.comparable == (len(picks) <= 1)


def test_identical_records_are_comparable() -> None:
    result = diff_records(BASE, rec(seed=1))
    assert result.comparable and result.differences == []


def test_derived_differences_follow_and_do_not_count() -> None:
    result = diff_records(rec(seed=1, critic={"topology": "unified"}), BASE)
    assert [d.path for d in result.differences] == ["critic.topology"]
    assert result.comparable
    assert "derived.n_critics" in [d.path for d in result.derived]


def test_git_state_and_versions_count_but_time_and_host_do_not() -> None:
    p = PROV.model_copy(
        update={"created_utc": "1999-01-01T00:00:00+00:00", "host": "elsewhere", "platform": "x"}
    )
    assert diff_records(BASE, BASE.model_copy(update={"provenance": p})).differences == []
    git = PROV.git.model_copy(update={"commit": "0" * 40, "dirty": not PROV.git.dirty})
    versions = dict(PROV.versions, torch="0.0.1")
    other = BASE.model_copy(
        update={"provenance": PROV.model_copy(update={"git": git, "versions": versions})}
    )
    result = diff_records(BASE, other)
    assert {d.path for d in result.differences} == {
        "provenance.git.commit",
        "provenance.git.dirty",
        "provenance.versions.torch",
    }
    assert not result.comparable


def test_ignore_drops_fields_and_says_so() -> None:
    other = rec(seed=2, ppo={"gamma": 0.98})
    assert not diff_records(BASE, other).comparable
    result = diff_records(BASE, other, ignore=["seed"])
    assert result.comparable and result.ignored == ["seed"]
    assert [d.path for d in result.ignored_differences] == ["seed"]
    with pytest.raises(UserError, match=r"--ignore: ppo\.gama: no such field"):
        diff_records(BASE, other, ignore=["ppo.gama"])


def test_lists_are_compared_by_index() -> None:
    a = rec(seed=1, curriculum={"schedule": "custom", "levels": [{}, {"pos_threshold": 0.1}]})
    b = rec(seed=1, curriculum={"schedule": "custom", "levels": [{}, {"pos_threshold": 0.05}, {}]})
    paths = [d.path for d in diff_records(a, b).differences]
    assert paths == ["curriculum.levels[1].pos_threshold", "curriculum.levels[2]"]


def test_inputs_of_every_kind(tmp_path: Path) -> None:
    sweep = load_sweep(write(tmp_path / "s.yaml", SMALL_SWEEP))
    plan = plan_sweep(sweep)
    records = tmp_path / "records"
    dirs = materialize(plan, records)
    by_dir = load_comparable(str(dirs[0]), records_dir=records)
    by_file = load_comparable(str(dirs[0] / "record.json"), records_dir=records)
    by_id = load_comparable(plan.runs[0].run_id, records_dir=records)
    assert by_dir == by_file == by_id == plan.runs[0].record
    spec = write(tmp_path / "spec.yaml", "seed: 1\n")
    assert load_comparable(str(spec), records_dir=records).config == BASE.config
    with pytest.raises(UserError, match="neither a run directory"):
        load_comparable("no-such-run", records_dir=records)
    # same seed, other topology: comparable; other seed too: refused
    a, b, c = (load_comparable(str(d), records_dir=records) for d in (dirs[0], dirs[2], dirs[3]))
    assert diff_records(a, b).comparable and not diff_records(a, c).comparable


def test_tampered_input_is_refused(tmp_path: Path) -> None:
    write_record(tmp_path, BASE)
    data = json.loads((tmp_path / "record.json").read_text())
    data["config"]["seed"] = 7
    (tmp_path / "record.json").write_text(json.dumps(data))
    with pytest.raises(UserError, match="config_hash: does not match"):
        load_comparable(str(tmp_path), records_dir=tmp_path)


# The golden test: every confound of the paper's two runs (NOTES.md; Sec. IV-D), named.
PAPER_CONFOUNDS = [
    "actions.arm.extra_unapplied",  # 12 vs 5 arm outputs
    "critic.reward_routing",
    "critic.topology",
    "curriculum.levels",
    "curriculum.schedule",  # 40 vs 13 levels
    "optimizer.split",
    "ppo.ratio",
    "ppo.reward_clamp",
    "rewards.arm.gripper",  # S6u's extra, never-active gripper term
    "rewards.loco.vx",  # 3.0 vs 5.0
]


def test_paper_diff_refuses_and_names_every_confound(g1_env: Path) -> None:
    s6u = load_comparable(str(SWEEPS / "paper" / "s6u.yaml"), records_dir=Path("run_records"))
    s6s = load_comparable(str(SWEEPS / "paper" / "s6s.yaml"), records_dir=Path("run_records"))
    result = diff_records(s6u, s6s)
    assert not result.comparable
    assert confounds(result.differences) == PAPER_CONFOUNDS
    values = {d.path: (d.a, d.b) for d in result.differences}
    assert values["rewards.loco.vx"] == (3.0, 5.0)
    assert values["actions.arm.extra_unapplied"] == (7, 0)
    assert values["curriculum.schedule"] == ("paper_s6u_40", "paper_table1")
    assert values["ppo.reward_clamp"] == ([-10.0, 50.0], None)
    derived = {d.path: (d.a, d.b) for d in result.derived}
    assert derived["derived.arm.action"] == (12, 5)
    assert s6u.config.derived.loco.action == s6s.config.derived.loco.action == 12
    assert s6u.config.seed is None and s6s.config.seed is None
    # the 27 levels S6s does not have are reported whole
    assert values["curriculum.levels[39]"][1] is ABSENT


def test_critic_only_pair_lists_implied_differences_with_cause_and_stays_comparable() -> None:
    unified = rec(seed=1, critic={"topology": "unified"})
    result = diff_records(unified, BASE)
    assert result.comparable and [d.path for d in result.differences] == ["critic.topology"]
    implied = {d.what: d for d in result.implied}
    assert set(implied) == {
        "critic network",
        "credit",
        "value heads",
        "advantage normalisation",
        "reward clamp",
        "value clip",
        "optimiser and clip groups",
    }
    assert all(d.cause == ("critic.topology",) for d in result.implied)
    assert (implied["critic network"].a, implied["critic network"].b) == ("shared", "per_branch")
    assert (implied["credit"].a, implied["credit"].b) == ("summed", "per_branch")
    assert "learns loco + arm, serves loco+arm" in implied["value heads"].a
    assert "on loco + arm" in implied["value clip"].a and "on loco;" in implied["value clip"].b
    # the actors' groups are the same in both arms (optimizer.split per_network)
    for side in (implied["optimiser and clip groups"].a, implied["optimiser and clip groups"].b):
        assert side.startswith("actor.loco = actor.loco; actor.arm = actor.arm; critic.")
    as_json = result.to_json()["implied"]
    assert as_json[0]["cause"] == ["critic.topology"]


def test_no_implied_differences_where_the_structure_is_equal() -> None:
    assert diff_records(rec(seed=2), BASE).implied == []
    gamma = diff_records(rec(seed=1, ppo={"gamma": 0.98}), BASE)
    assert gamma.comparable and gamma.implied == []
    clip = diff_records(rec(seed=1, ppo={"value_clip_scale": "return_std"}), BASE)
    assert [d.what for d in clip.implied] == ["value clip"]
    assert clip.implied[0].cause == ("ppo.value_clip_scale",)


@pytest.mark.slow
def test_shipped_sweeps_share_arms_as_one_record() -> None:
    """critic_only, network_only and credit_only: an arm two sweeps have is one config hash."""
    hashes: dict[tuple[str, str, int], dict[str, str]] = {}
    for name in ("critic_only", "network_only", "credit_only"):
        sweep = load_sweep(SWEEPS / f"{name}.yaml")
        for budget in ("smoke", "quick"):
            for r in plan_sweep(sweep, budget=budget).runs:
                hashes.setdefault((r.value, budget, r.seed), {})[name] = r.config_hash
    shared = {k: v for k, v in hashes.items() if len(v) > 1}
    assert {k[0] for k in shared} == {"unified", "per_branch", "multi_head"}
    # the seeds all three plan (critic_only's sequential design plans one more, its last look's)
    seeds = min(
        len(load_sweep(SWEEPS / f"{n}.yaml").seeds)
        for n in ("critic_only", "network_only", "credit_only")
    )
    assert len(shared) == 3 * 2 * seeds  # each arm value, both budgets, every shared seed
    for by_sweep in shared.values():
        assert len(set(by_sweep.values())) == 1, by_sweep
