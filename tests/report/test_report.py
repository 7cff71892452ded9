"""`ablate report`: its outputs on a 3 vs 3 sweep, and each refusal (nothing written)."""

from __future__ import annotations

import json

import pytest

from ablate.errors import UserError
from ablate.io import atomic_write_json
from ablate.report.build import make_report
from ablate.spec.schema import LOCO_REWARDS_DEFAULT
from tests.report.helpers import SWEEP, make_run


def test_report_outputs_on_3v3(make_sweep):
    records = make_sweep({"unified": [0.50, 0.55, 0.60], "per_branch": [0.70, 0.72, 0.80]})
    r = make_report(records, SWEEP, baseline="unified")
    out = records / SWEEP / "report"
    assert {p.name for p in out.iterdir()} == {
        "report.md",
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
    assert "Holm over" in md and "Training-time metrics" in md
    assert "| Validated reach rate | 55.0% [" in md  # mean with its interval
    # training-time metrics of the same runs sit beside the benchmark
    assert any(row["metric"] == "reward_arm" for row in r["training"])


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
    _refused(records, r"per_branch has 2 done .*not compared: .*s2 \(state failed\)")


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
    run = tmp_path / SWEEP / "per_branch-s2"
    data = json.loads((run / "eval.json").read_text())
    data["protocol_hash"] = "0" * 64
    atomic_write_json(run / "eval.json", data)
    _refused(records, r"eval\.json: was evaluated under protocol 000000000000, not the record's")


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
    rec = tmp_path / SWEEP / "unified-s0" / "record.json"
    data = json.loads(rec.read_text())
    data["config"]["ppo"]["gamma"] = 0.9
    rec.write_text(json.dumps(data))
    _refused(records, r"config_hash: does not match")


def test_holm_over_several_metrics_is_said(make_sweep):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.9]})
    one = make_report(records, SWEEP, ["standing.validated_reach_rate"], baseline="unified")
    assert one["multiple_testing"] == "one test, no correction"
    two = make_report(
        records,
        SWEEP,
        ["standing.validated_reach_rate", "walking.timeout_rate"],
        baseline="unified",
    )
    assert two["multiple_testing"].startswith("Holm over 2 tests")
    c = two["comparisons"][0]
    assert c["permutation_p_adjusted"] >= c["permutation_p"]


def test_refuses_different_target_sequences(make_sweep, tmp_path):
    records = make_sweep({"unified": [0.5, 0.6, 0.7], "per_branch": [0.6, 0.7, 0.8]})
    run = tmp_path / SWEEP / "unified-s1"
    data = json.loads((run / "eval.json").read_text())
    data["target_sequence_sha256"] = "cd" * 32
    atomic_write_json(run / "eval.json", data)
    _refused(records, r"runs met 2 different target sequences under one protocol")
