"""`ablate report`: its outputs on a 3 vs 3 sweep, and each refusal (nothing written)."""

from __future__ import annotations

import json

import pytest

from ablate.errors import UserError
from ablate.io import atomic_write_json
from ablate.report.build import make_report
from ablate.rundir.binding import seal
from ablate.spec.schema import LOCO_REWARDS_DEFAULT
from tests.report.helpers import SWEEP, make_run, run_path


@pytest.mark.slow
def test_report_outputs_on_3v3(make_sweep):
    records = make_sweep({"unified": [0.50, 0.55, 0.60], "per_branch": [0.70, 0.72, 0.80]})
    r = make_report(records, SWEEP, baseline="unified")
    out = records / SWEEP / "report"
    assert {p.name for p in out.iterdir()} == {
        "report.md",
        "report.html",
        "report.json",
        "learning_curves.png",
        "benchmark.png",
    }
    for png in ("learning_curves.png", "benchmark.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((out / "report.json").read_text())
    assert data["arms"] == ["unified", "per_branch"] and data["seeds"] == [0, 1, 2]
    c = next(c for c in data["comparisons"] if c["metric"] == "standing.validated_reach_rate")
    assert c["x"]["values"] == [0.50, 0.55, 0.60] and c["y"]["values"] == [0.70, 0.72, 0.80]
    assert c["permutation_p"] == pytest.approx(0.10)  # fully separated 3 vs 3
    assert c["sign_flip_p"] == pytest.approx(0.25)  # 3 pairs, all positive: 2/8
    assert not c["established"]
    md = (out / "report.md").read_text()
    assert "not established at n=3 vs 3; the smallest possible exact p is 0.1" in md
    assert "no difference" not in md.lower()
    assert "Training-time metrics" in md
    # a 3-seed design can never reach alpha: the verdict opens with it, the report is exploratory
    verdict = md.split("## Verdict\n\n", 1)[1]
    assert verdict.startswith("**Exploratory:** this design cannot reach alpha = 0.05")
    assert not data["confirmatory"] and data["design"]["min_p"] == pytest.approx(0.1)
    assert "would be detected with" not in md
    assert "| Validated reach rate | 55.0% [" in md  # mean with its interval
    # the pairing sentence names what the one varied field implies, not "differs only in"
    assert "every pair of runs differs in one field, `critic.topology`, and the seed" in md
    assert "- critic network (`per_branch`): shared vs per_branch" in md
    assert "- credit (`per_branch`): summed vs per_branch" in md
    assert "differs only in" not in md
    assert {d["what"] for d in data["implied"]} >= {"critic network", "credit", "value heads"}
    assert all(d["cause"] == ["critic.topology"] for d in data["implied"])
    # training-time metrics of the same runs sit beside the benchmark
    assert any(row["metric"] == "reward_arm" for row in r["training"])


def test_report_counts_the_platforms_the_runs_were_computed_on(tmp_path):
    # two machines trained the seeds; one evaluated them all; one run predates the field
    trained_on = {"unified": ["cpu A", "cpu B", "cpu A"], "per_branch": ["cpu A", "cpu A", None]}
    for arm, platforms in trained_on.items():
        for seed, trained in enumerate(platforms):
            make_run(
                tmp_path,
                arm,
                seed,
                standing={"validated_reach_rate": 0.1 * seed},
                trained_on=trained,
                evaluated_on="cpu A",
            )
    r = make_report(tmp_path, SWEEP, baseline="unified", figures=False)
    assert r["numerics"] == {
        "trained": {"cpu A": 4, "cpu B": 1, "not recorded": 1},
        "evaluated": {"cpu A": 6},
    }
    md = (tmp_path / SWEEP / "report" / "report.md").read_text()
    assert "- Trained on: cpu A (4 runs); cpu B (1 runs); not recorded (1 runs)." in md
    assert "- Evaluated on: cpu A (6 runs)." in md


@pytest.mark.slow
def test_report_is_reproducible(make_sweep):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.9]})
    make_report(records, SWEEP, baseline="unified")
    first = (records / SWEEP / "report" / "report.json").read_bytes()
    make_report(records, SWEEP, baseline="unified")
    assert (records / SWEEP / "report" / "report.json").read_bytes() == first


def _refused(records, match, **kw):
    with pytest.raises(UserError, match=match):
        make_report(records, SWEEP, **kw)
    assert not (records / SWEEP / "report").exists()


def test_refuses_fewer_than_three_per_arm(make_sweep):
    records = make_sweep({"unified": [0.5, 0.6], "per_branch": [0.6, 0.7]})
    _refused(
        records, r"arm critic.topology=\w+ has 2 done and evaluated runs; a report needs at least 3"
    )


def test_refuses_when_a_run_is_not_done_or_not_evaluated(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7]})
    make_run(tmp_path, "per_branch", 2, state="failed")
    _refused(records, r"per_branch has 2 done .*not compared: .*s2-\w{8} \(state failed\)")


def test_refuses_unevaluated_run(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7]})
    make_run(tmp_path, "per_branch", 2, evaluated=False)
    _refused(records, r"not evaluated \(no eval.json\)")


def test_refuses_a_second_differing_field(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7]})
    make_run(
        tmp_path,
        "per_branch",
        2,
        spec_changes={"rewards": {"loco": {**LOCO_REWARDS_DEFAULT, "vx": 3.0}}},
    )
    _refused(records, r"differ in rewards\.loco\.vx, not only in critic\.topology")


def test_refuses_different_budgets(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7]})
    make_run(tmp_path, "per_branch", 2, spec_changes={"budget": {"iterations": 5}})
    # the diff rule names the field first; the budget rule is the same fact said plainly
    _refused(records, r"budget\.iterations")


def test_refuses_another_protocol(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.8]})
    run = run_path(tmp_path, "per_branch", 2)
    data = json.loads((run / "eval.json").read_text())
    data["protocol_hash"] = "0" * 64
    atomic_write_json(run / "eval.json", seal(data))
    _refused(records, r"eval\.json: protocol_hash: is '0000000000000000', this run's is")


def test_refuses_different_seed_sets(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7]})
    make_run(tmp_path, "per_branch", 7)
    _refused(
        records,
        r"arms use different seeds \(unified: \[0, 1, 2\], per_branch: \[0, 1, 7\]\)",
        baseline="unified",
    )


def test_refuses_unknown_metric_and_missing_sweep(make_sweep):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.8]})
    _refused(records, r"unknown metric 'standing.speed'", metrics=["standing.speed"])
    with pytest.raises(UserError, match="no sweep 'nope'"):
        make_report(records, "nope")


def test_refuses_tampered_record(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.8]})
    rec = run_path(tmp_path, "unified", 0) / "record.json"
    data = json.loads(rec.read_text())
    data["config"]["ppo"]["gamma"] = 0.9
    rec.write_text(json.dumps(data))
    _refused(records, r"config_hash: does not match")


def _two_metric_sweep(root, n=3):
    vals = {"unified": [0.5, 0.6, 0.7, 0.55, 0.65], "per_branch": [0.8, 0.9, 0.95, 0.85, 0.88]}
    for arm, vs in vals.items():
        for seed, v in enumerate(vs[:n]):
            make_run(
                root,
                arm,
                seed,
                standing={"validated_reach_rate": v, "validated_per_1k_steps": 10 * v},
            )
    return root


def test_holm_covers_only_the_confirmatory_family(tmp_path):
    records = _two_metric_sweep(tmp_path)
    one = make_report(
        records, SWEEP, ["standing.validated_reach_rate"], baseline="unified", figures=False
    )
    assert one["multiple_testing"] == "one confirmatory test, no correction"
    # the secondary metrics are compared too, but neither corrected nor counted in Holm
    secondary = {c["metric"] for c in one["exploratory"]}
    assert "standing.validated_per_1k_steps" in secondary
    c = one["comparisons"][0]
    assert c["permutation_p_adjusted"] == c["permutation_p"]
    two = make_report(
        records,
        SWEEP,
        ["standing.validated_reach_rate", "standing.validated_per_1k_steps"],
        baseline="unified",
        figures=False,
    )
    assert two["multiple_testing"].startswith("Holm over 2 tests")
    c = two["comparisons"][0]
    assert c["permutation_p_adjusted"] >= c["permutation_p"]
    assert two["design"]["n_tests"] == 2
    assert "--metric" in " ".join(two["exploratory_why"])  # a family chosen after the fact


def test_unmeasurable_metrics_are_left_out_with_the_reason(tmp_path):
    records = _two_metric_sweep(tmp_path)
    r = make_report(
        records,
        SWEEP,
        ["standing.validated_reach_rate", "standing.timeout_rate", "walking.validated_reach_rate"],
        baseline="unified",
        figures=False,
    )
    # the runs never left level 2 of paper_table1: no velocity command was ever trained
    assert "no run trained with a velocity command" in r["excluded"]["walking.validated_reach_rate"]
    assert "every run of every arm gave 0.4" in r["excluded"]["standing.timeout_rate"]
    assert r["tested_metrics"] == ["standing.validated_reach_rate"]
    assert r["design"]["n_tests"] == 1
    walking = next(c for c in r["conditions"] if c["mode"] == "walking")
    assert not walking["trained"] and walking["last_reached_index"] == 2
    standing = next(c for c in r["conditions"] if c["mode"] == "standing")
    assert any("support" in d for d in standing["differences"])
    # level 2 draws half its targets relative to the hand; the protocol's are all absolute
    assert "target_mode: trained mixed, protocol absolute" in standing["differences"]
    md = (records / SWEEP / "report" / "report.md").read_text()
    assert "## Training conditions against the protocol" in md and "left out" in md
    assert "| standing | target_mode | absolute | L2: mixed |" in md
    assert "1 env(s) x 3000 steps per mode" in md


@pytest.mark.slow
def test_no_printed_interval_of_a_rate_leaves_the_unit_interval(make_sweep):
    import re

    records = make_sweep({"unified": [0.0, 0.02, 0.12], "per_branch": [0.9, 1.0, 0.98]})
    r = make_report(records, SWEEP, baseline="unified")
    md = (records / SWEEP / "report" / "report.md").read_text()
    intervals = re.findall(r"\[(-?[\d.]+)%, (-?[\d.]+)%\]", md)
    assert intervals
    row = next(t for t in r["table"] if t["metric"] == "standing.validated_reach_rate")
    assert row["arms"]["unified"]["clipped"] and row["arms"]["unified"]["ci_low"] == 0.0
    for lo, hi in intervals:
        # an arm's rate in [0, 100]%, a difference of rates in [-100, 100]%
        assert -100.0 <= float(lo) <= float(hi) <= 100.0
    arm_cells = re.findall(r"\| ([\d.]+)% \[(-?[\d.]+)%, (-?[\d.]+)%\]", md)
    for _, lo, hi in arm_cells:
        assert 0.0 <= float(lo) <= float(hi) <= 100.0


@pytest.mark.slow
def test_the_analysis_journalled_before_the_first_run_is_compared(tmp_path):
    from ablate.report.preregistration import sweep_design
    from ablate.rundir.analysis_journal import record_analysis
    from ablate.spec.analysis import Analysis

    records = _two_metric_sweep(tmp_path, n=5)
    dirs = sorted(p for p in (records / SWEEP).iterdir() if (p / "record.json").exists())
    done = {d: (d / "status.json").read_bytes() for d in dirs}  # done, with its manifest
    for d in dirs:  # the journal is written before any run started
        (d / "status.json").write_text('{"state": "planned"}')
    pre = Analysis(baseline="unified", smallest_effect=0.1, noise_sd=0.1)
    record_analysis(
        records / SWEEP, pre, dirs, sweep_design(pre, ["unified", "per_branch"], 5), budget=None
    )
    for d in dirs:
        (d / "status.json").write_bytes(done[d])
    same = make_report(records, SWEEP, analysis=pre, figures=False)
    assert same["preregistration"]["status"] == "equal" and same["confirmatory"]
    assert same["design"]["can_reach_alpha"] and same["comparisons"][0]["established"]
    changed = make_report(
        records, SWEEP, analysis=pre.model_copy(update={"alpha": 0.1}), figures=False
    )
    assert changed["preregistration"]["status"] == "differs" and not changed["confirmatory"]
    md = (records / SWEEP / "report" / "report.md").read_text()
    assert "differs from the one recorded before the first of these runs started" in md


def test_seeds_added_after_done_ones_keep_their_preregistration(tmp_path):
    """A launch that adds seeds journals its analysis while the first seeds are done: the
    new seeds' runs were fixed before they started, the done ones were not."""
    from ablate.report.preregistration import sweep_design
    from ablate.rundir.analysis_journal import JOURNAL, preregistered_entry, record_analysis
    from ablate.spec.analysis import Analysis

    records = _two_metric_sweep(tmp_path, n=5)
    dirs = sorted(p for p in (records / SWEEP).iterdir() if (p / "record.json").exists())
    done, added = dirs[:2], dirs[2:]
    statuses = {d: (d / "status.json").read_bytes() for d in added}
    for d in added:
        (d / "status.json").write_text('{"state": "planned"}')
    pre = Analysis(baseline="unified", smallest_effect=0.1, noise_sd=0.1)
    entry = record_analysis(
        records / SWEEP, pre, dirs, sweep_design(pre, ["unified", "per_branch"], 5), budget=None
    )
    for d in added:
        (d / "status.json").write_bytes(statuses[d])
    assert not entry["before_first_run"]
    assert entry["started_run_ids"] == sorted(d.name for d in done)
    found = preregistered_entry(records / SWEEP, [d.name for d in added])
    assert found is not None and found["recorded_utc"] == entry["recorded_utc"]
    assert preregistered_entry(records / SWEEP, [d.name for d in dirs]) is None
    assert preregistered_entry(records / SWEEP, [done[0].name, added[0].name]) is None
    # an entry journalled before the list existed counts only if nothing of its launch started
    legacy = {k: v for k, v in entry.items() if k != "started_run_ids"}
    (records / SWEEP / JOURNAL).write_text(json.dumps({"entries": [legacy]}))
    assert preregistered_entry(records / SWEEP, [d.name for d in added]) is None


def test_refuses_different_target_sequences(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.8]})
    run = run_path(tmp_path, "unified", 1)
    data = json.loads((run / "eval.json").read_text())
    data["target_sequence_sha256"] = "cd" * 32
    atomic_write_json(run / "eval.json", seal(data))  # a sealed eval of another sequence
    _refused(records, r"runs met 2 different target sequences under one protocol")


def test_a_mode_outside_the_records_protocol_is_not_reported(make_sweep):
    # the records' protocol evaluates standing only; each eval.json still holds a walking
    # section (as an explicit `ablate eval --mode both` would write): it is not the study's
    standing_only = {"evaluation": {"modes": ["standing"]}}
    records = make_sweep(
        {"unified": [0.50, 0.55, 0.60], "per_branch": [0.70, 0.72, 0.80]},
        spec_changes=standing_only,
    )
    r = make_report(records, SWEEP, baseline="unified", figures=False)
    assert [c["mode"] for c in r["conditions"]] == ["standing"]
    assert not any(row["metric"].startswith("walking.") for row in r["table"])
    walking = [m for m in r["untested"] if m.startswith("walking.")]
    assert walking and all("not in the protocol" in r["untested"][m] for m in walking)
    markdown = (records / SWEEP / "report" / "report.md").read_text()
    said = [line for line in markdown.splitlines() if "not in the protocol" in line]
    assert len(said) == 1 and all(m in said[0] for m in walking)  # one line, every metric named
    with pytest.raises(UserError, match="the runs' protocol does not evaluate"):
        make_report(records, SWEEP, ["walking.validated_reach_rate"], figures=False)


def test_walking_is_trained_only_where_the_runs_own_curriculum_commanded_it(make_sweep):
    """A frozen parent that saw velocity commands does not make the children's walking trained."""
    from ablate.spec.record import make_record, write_record
    from ablate.spec.resolve import resolve
    from ablate.spec.schema import RunSpec
    from tests.report.helpers import write_telemetry

    commanded = {"vx": [0.0, 0.5], "vy": [0.0, 0.0], "vyaw": [0.0, 0.0]}
    parent = resolve(
        RunSpec.model_validate(
            {
                "seed": 1,
                "budget": {"n_envs": 8, "iterations": 4},
                "ppo": {"minibatch_size": 64},
                "curriculum": {
                    "schedule": "custom",
                    "levels": [
                        {"support": 0.5, "commands": commanded, "success_rate": 0.3},
                        {"support": 0.0, "commands": commanded, "success_rate": None},
                    ],
                },
            }
        )
    )
    rec = make_record(parent)
    parent_dir = "_parents/humanoid-" + rec.config_hash[:16]
    stage = {
        "branch": "loco",
        "checkpoint": f"{parent_dir}/checkpoints/final.safetensors",
        "parent": rec.config_hash,
        "frozen": True,
        "checkpoint_sha256": "ab" * 32,  # a done child is bound to its parent's weights
    }
    records = make_sweep(
        {"unified": [0.50, 0.55, 0.60], "per_branch": [0.70, 0.72, 0.80]},
        spec_changes={"transfer": [stage]},
    )
    write_record(records / parent_dir, rec)
    write_telemetry(records / parent_dir / "telemetry.mcap", [{"curriculum_level": 1}])

    r = make_report(records, SWEEP, baseline="unified", figures=False)
    walking = next(c for c in r["conditions"] if c["mode"] == "walking")
    # the children stayed on Table I's stand+reach levels (commands 0): walking is untrained
    assert not walking["trained"]
    assert "only the parent stage saw commands" in walking["why_untrained"]
    assert "walking.validated_reach_rate" in r["excluded"]
    # the parent's conditions are shown as the parent's
    assert walking["parent"]["run_id"] == parent_dir
    assert list(walking["parent"]["supports"]) == [0.5, 0.0] and walking["parent"]["commanded"]
    md = (records / SWEEP / "report" / "report.md").read_text()
    assert f"- Parent stage: parent {parent_dir} (loco branch, frozen in the children)" in md
    assert "ended on L1 of L0-L1" in md


def test_the_parent_line_says_when_the_frozen_branch_acts_on_its_mean() -> None:
    from ablate.report.conditions import ParentConditions

    def line(**kw: str) -> str:
        return ParentConditions("p", "loco", True, (0.0,), False, 0, 1, **kw).line()

    assert "(loco branch, frozen in the children)" in line()  # sample: as before
    assert "(loco branch, frozen, acting on its mean, in the children)" in line(
        frozen_actions="mean"
    )


def test_falls_are_reported_per_1k_env_steps_whatever_the_protocols_env_count(tmp_path):
    # 48 falls over 16 envs x 3,000 steps and 3 over 1 env x 3,000 are the same rate
    for seed, (falls, steps) in enumerate([(48, 48_000), (3, 3_000), (6, 3_000)]):
        for arm in ("unified", "per_branch"):
            make_run(tmp_path, arm, seed, standing={"falls": falls, "steps": steps})
    r = make_report(tmp_path, SWEEP, baseline="unified", figures=False)
    row = next(t for t in r["table"] if t["metric"] == "standing.falls_per_1k_steps")
    per_run = [
        run["eval"]["standing.falls_per_1k_steps"] for run in r["runs"] if run["arm"] == "unified"
    ]
    assert sorted(per_run) == [1.0, 1.0, 2.0]
    assert row["arms"]["unified"]["mean"] == pytest.approx(4.0 / 3.0)
    md = (tmp_path / SWEEP / "report" / "report.md").read_text()
    assert "| Falls / 1K steps |" in md and "Falls (total over the mode's env steps)" in md


@pytest.mark.slow
def test_a_report_of_12_seeds_per_arm_is_made_with_monte_carlo_p(tmp_path):
    # beyond 11 vs 11 the splits are not enumerated; the report used to end in a ValueError
    for seed in range(12):
        make_run(tmp_path, "unified", seed, standing={"validated_reach_rate": 0.1 + 0.01 * seed})
        make_run(tmp_path, "per_branch", seed, standing={"validated_reach_rate": 0.2 + 0.01 * seed})
    r = make_report(tmp_path, SWEEP, baseline="unified", figures=False)
    c = r["comparisons"][0]
    assert c["established"] and not c["permutation_exact"]
    assert c["permutation_p"] < 1e-4
    md = (tmp_path / SWEEP / "report" / "report.md").read_text()
    assert "Monte Carlo permutation p" in md and "200,000 random ones (seed 0)" in md


# the protocol is level 2's conditions (0.08 m, targets 0.18-0.40 m, absolute among mixed)
_THREE_LEVELS = [
    {"support": 0.0, "pos_threshold": 0.1, "target": {"radius": [0.18, 0.30]}},
    {"support": 0.0, "pos_threshold": 0.09, "target": {"radius": [0.18, 0.35]}},
    {
        "support": 0.0,
        "pos_threshold": 0.08,
        "target": {"radius": [0.18, 0.40], "mode": "mixed"},
        "success_rate": None,
    },
]


def _three_level_sweep(root, stops: dict[tuple[str, int], int]):
    """Three seeds per arm on _THREE_LEVELS; ``stops``: (arm, seed) -> final level (else 2)."""
    changes = {
        "curriculum": {"schedule": "custom", "levels": _THREE_LEVELS},
        "evaluation": {"support": 0.0, "pos_threshold": 0.08, "modes": ["standing"]},
    }
    for arm in ("unified", "per_branch"):
        for seed in range(3):
            make_run(
                root,
                arm,
                seed,
                spec_changes=changes,
                standing={"validated_reach_rate": 0.1 * seed + (arm == "per_branch")},
                final_level=stops.get((arm, seed), 2),
            )
    return make_report(root, SWEEP, baseline="unified", figures=False)


def test_runs_evaluated_beyond_the_levels_they_reached_are_counted_per_arm(tmp_path):
    r = _three_level_sweep(tmp_path, {("unified", 0): 0})
    (standing,) = r["conditions"]
    assert standing["short"] == {
        "unified": [["pos_threshold", "target_radius", "target_mode"], [], []],
        "per_branch": [[], [], []],
    }
    md = (tmp_path / SWEEP / "report" / "report.md").read_text()
    assert (
        "- standing: 1 of 6 runs never trained on conditions as demanding as the protocol's"
        in md.split("## Design")[0]  # beside the verdict
    )
    assert (
        "per_branch 3 of 3; unified 2 of 3, the others short on pos_threshold 1, "
        "target_radius 1, target_mode 1." in md
    )


def test_no_caveat_beside_the_verdict_where_every_run_trained_on_the_protocols_conditions(
    tmp_path,
):
    r = _three_level_sweep(tmp_path, {})
    (standing,) = r["conditions"]
    assert standing["short"] == {"unified": [[], [], []], "per_branch": [[], [], []]}
    md = (tmp_path / SWEEP / "report" / "report.md").read_text()
    assert "never trained on conditions" not in md
    assert "per_branch 3 of 3; unified 3 of 3." in md


def test_every_view_is_rendered_from_the_computed_report(make_sweep):
    """report.md, report.json and report.html on disk are the views of one computed Report."""
    import dataclasses

    from ablate.io import json_bytes
    from ablate.report.choose import choose_analysis
    from ablate.report.compute import compute_report
    from ablate.report.html import render_html
    from ablate.report.json_view import report_json
    from ablate.report.load import read_sweep
    from ablate.report.markdown import render_markdown
    from ablate.report.model import Report

    records = make_sweep({"unified": [0.50, 0.55, 0.60], "per_branch": [0.70, 0.72, 0.80]})
    r = make_report(records, SWEEP, baseline="unified", figures=False)
    choice = choose_analysis(records, SWEEP, baseline="unified")
    report = compute_report(records, read_sweep(records, SWEEP, baseline="unified"), choice)
    assert isinstance(report, Report) and report.arms == ("unified", "per_branch")
    with pytest.raises(dataclasses.FrozenInstanceError):
        report.sweep = "other"  # type: ignore[misc]
    out = records / SWEEP / "report"
    markdown = render_markdown(report)
    assert (out / "report.md").read_text() == markdown
    assert (out / "report.json").read_bytes() == json_bytes(report_json(report))
    assert (out / "report.html").read_text() == render_html(report, markdown, {})
    assert {k: v for k, v in r.items() if k != "out_dir"} == report_json(report)
