"""A real 3-seed smoke sweep of sweeps/critic_only.yaml: plan, train, eval, report, and the CLI.

Smoke budget and 100 evaluation steps per mode (a --set on evaluation.steps_per_mode,
so both arms share the one shorter protocol).
"""

from __future__ import annotations

import json
import os

import pytest

from ablate.evaluate.harness import evaluate_run
from ablate.report.build import make_report
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.helpers import FIXED_CRITIC_ONLY, REPO, ablate

# the smoke sweep (module fixture) is trained once, in the process that runs every test here
pytestmark = pytest.mark.xdist_group("report_end_to_end")

SWEEP_FILE = REPO / "sweeps" / "critic_only.yaml"


@pytest.fixture(scope="module")
def smoke_sweep(tmp_path_factory):
    from ablate.learn.train import train_run

    records = tmp_path_factory.mktemp("records")
    plan = plan_sweep(
        load_sweep(SWEEP_FILE), seeds=3, budget="smoke", sets=["evaluation.steps_per_mode=100"]
    )
    materialize(plan, records)
    train_run(plan.parent.run_dir(records).path)  # stage 1; then the children's records bind it
    dirs = materialize(plan, records)
    for d in dirs:
        train_run(d)
    for d in dirs:
        evaluate_run(d)
    return records, plan.sweep.name, dirs


@pytest.mark.slow
def test_eval_writes_the_issue_fields(smoke_sweep):
    _, _, dirs = smoke_sweep
    data = json.loads((dirs[0] / "eval.json").read_text())
    assert len(data["protocol_hash"]) == 64 and len(data["target_sequence_sha256"]) == 64
    for mode in ("standing", "walking"):
        m = data[mode]
        for key in (
            "validated_reach_rate",
            "position_only_rate",
            "mean_time_to_reach_steps",
            "validated_per_1k_steps",
            "timeout_rate",
            "mean_displacement_m",
            "arm_action_magnitude",
            "falls",
            "targets",
            "validated",
            "timeouts",
            "steps",
        ):
            assert key in m
        assert m["steps"] == 100
    assert "velocity_tracking_error_xy_mps" in data["walking"]
    from mcap.reader import make_reader

    with open(dirs[0] / "eval.mcap", "rb") as f:
        rows = [
            json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/eval/step"])
        ]
    assert len(rows) == 200 and {r["mode"] for r in rows} == {"standing", "walking"}
    first = rows[0]
    assert len(first["ee_body"]) == len(first["target_body"]) == len(first["base_pos"]) == 3
    assert len(first["joint_pos"]) > 10 and first["outcome"] in {
        "none",
        "validated",
        "position_only",
        "timeout",
        "fall",
    }
    assert (
        sum(r["outcome"] == "fall" for r in rows if r["mode"] == "standing")
        == data["standing"]["falls"]
    )
    # matched targets: one sequence for every run of the sweep
    hashes = {json.loads((d / "eval.json").read_text())["target_sequence_sha256"] for d in dirs}
    assert len(hashes) == 1


@pytest.mark.slow
def test_eval_is_bit_identical_on_rerun(smoke_sweep):
    _, _, dirs = smoke_sweep
    before = ((dirs[1] / "eval.json").read_bytes(), (dirs[1] / "eval.mcap").read_bytes())
    evaluate_run(dirs[1])
    assert ((dirs[1] / "eval.json").read_bytes(), (dirs[1] / "eval.mcap").read_bytes()) == before


@pytest.mark.slow
def test_report_on_the_smoke_sweep(smoke_sweep):
    records, name, _ = smoke_sweep
    r = make_report(records, name, baseline="unified")
    out = records / name / "report"
    assert sorted(p.name for p in out.iterdir()) == [
        "benchmark.png",
        "learning_curves.png",
        "report.html",
        "report.json",
        "report.md",
    ]
    assert r["arms"] == ["unified", "per_branch"] and r["seeds"] == [1, 2, 3]
    assert all("not established at n=3 vs 3" in v for v in r["verdicts"])
    assert len(r["verdicts"]) + len(r["excluded"]) + len(r["untested"]) >= 1
    # three seeds per arm can never reach alpha: the verdict opens with it
    verdict = (out / "report.md").read_text().split("## Verdict\n\n", 1)[1]
    assert verdict.startswith("**Exploratory:** this design cannot reach alpha = 0.05")
    assert not r["confirmatory"] and r["preregistration"]["status"] == "not recorded"
    # the smoke curriculum never trains a velocity command: walking is not confirmatory
    assert [c["mode"] for c in r["conditions"]] == ["standing", "walking"]
    assert {row["metric"] for row in r["training"]} >= {
        "reward_loco",
        "reward_arm",
        "curriculum_level",
    }


@pytest.mark.slow
def test_cli_report_and_refusal(smoke_sweep):
    records, name, _ = smoke_sweep
    # the shipped sweep is sequential: its verdict is the looks' and these runs were not
    # launched by looks, so it refuses; the same sweep as a fixed design reports them
    sequential = ablate("report", str(SWEEP_FILE), "--records", str(records))
    assert sequential.returncode == 2 and "holds no look" in sequential.stderr
    res = ablate("report", str(FIXED_CRITIC_ONLY), "--records", str(records), "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["baseline"] == "unified"  # the sweep file's first value

    res = ablate("report", name, "--records", str(records), "--metric", "standing.bogus")
    assert res.returncode == 2
    assert res.stderr.startswith("ablate: error: ") and res.stderr.count("\n") == 1
    assert "Traceback" not in res.stderr


def _gl_backend_absent() -> str | None:
    import ctypes.util

    if (
        os.environ.get("MUJOCO_GL")
        or os.environ.get("DISPLAY")
        or ctypes.util.find_library("OSMesa")
    ):
        return None
    return "no GL backend: no display, MUJOCO_GL unset and no libOSMesa (apt-get install -y libosmesa6)"


@pytest.mark.skipif(_gl_backend_absent() is not None, reason=str(_gl_backend_absent()))
@pytest.mark.slow
def test_cli_eval_render_writes_an_image_strip(smoke_sweep):
    _, _, dirs = smoke_sweep
    # both modes, so the run keeps a complete eval.json for the other tests of this module
    res = ablate("eval", str(dirs[0]), "--mode", "both", "--render")
    assert res.returncode == 0, res.stderr
    png = dirs[0] / "eval_render.png"
    assert png.read_bytes()[:4] == b"\x89PNG"
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[1] > 4 * img.shape[0]  # a strip of frames
    assert img[..., :3].std() > 0.05  # not a blank canvas
