"""A design that cannot mean anything is refused before anything is written, and a plan's
cost is bounded: each case through the CLI (exit 2, one line, the tree unchanged)."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest
import yaml

from ablate.spec.record import config_hash
from ablate.spec.resolve import resolve
from ablate.spec.robots import default_mjcf
from ablate.spec.schema import RunSpec
from ablate.spec.sweep import load_sweep, plan_sweep
from ablate.spec.sweep.load import MAX_RUNS
from tests.helpers import ablate
from tests.spec.helpers import SWEEPS, write

HEAD = """\
name: t
base:
  budget: {n_envs: 4, rollout_steps: 8, iterations: 1}
  ppo: {minibatch_size: 16}
seeds: 2
"""


def _humanoid() -> Path:
    path = default_mjcf("humanoid")
    assert path is not None
    return path


def _tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root``: a file's bytes, None for a folder."""
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


def _sweep(tmp_path: Path, vary: str) -> Path:
    """A sweep beside copies of the humanoid model: ``a.xml``, ``b.xml``, ``a b.xml``,
    ``a_b.xml`` (the same bytes) and ``other.xml`` (other bytes)."""
    model = _humanoid()
    for name in ("a.xml", "b.xml", "a b.xml", "a_b.xml"):
        shutil.copyfile(model, tmp_path / name)
    (tmp_path / "other.xml").write_bytes(model.read_bytes() + b"\n<!-- another model -->\n")
    return write(tmp_path / "s.yaml", HEAD + "vary:\n" + vary)


SHA = hashlib.sha256(_humanoid().read_bytes()).hexdigest()

# (case, vary text, the message after "ablate: error: <sweep>: ")
CASES = [
    (
        "same configuration",
        "  robot.mjcf: [a.xml, b.xml]\n",
        'vary.robot.mjcf: values [0] "a.xml" and [1] "b.xml" resolve to the same configuration '
        "(config hash {h} at seed 1): an arm would be compared with itself; vary a field whose "
        "values change what is trained",
    ),
    (
        "a sha256 that resolution fills in",
        f"  robot.mjcf_sha256: [null, {SHA}]\n",
        f'vary.robot.mjcf_sha256: values [0] null and [1] "{SHA}" resolve to the same '
        "configuration (config hash {h} at seed 1): an arm would be compared with itself; "
        "vary a field whose values change what is trained",
    ),
    (
        "run ids collide",
        '  robot.mjcf: ["a b.xml", "a_b.xml"]\n',
        'vary.robot.mjcf: values [0] "a b.xml" and [1] "a_b.xml" give the same run id '
        "t-a_b.xml-s1-{h8} (a run id keeps a value's letters, digits and dots): one arm's runs "
        "would overwrite the other's; give values that differ in those characters",
    ),
    (
        "a label that does not follow",
        "  robot.end_effector_offset: [null, [0.2, 0.2, 0.2]]\n",
        "vary.robot.end_effector_offset: value [0] null resolves to [0.18, 0.18, 0.18] in the "
        "resolved config, so its runs' labels would not follow from their configs (every reader "
        "refuses such a record); give the value as it resolves",
    ),
    (
        "a relative model path (its label is the absolute path)",
        "  robot.mjcf: [a.xml, other.xml]\n",
        'vary.robot.mjcf: value [0] "a.xml" resolves to "{dir}/a.xml" in the resolved config, '
        "so its runs' labels would not follow from their configs (every reader refuses such a "
        "record); give the value as it resolves",
    ),
    (
        "an evaluation field",
        "  evaluation.min_target_distance: [0.12, 0.2]\n",
        "vary.evaluation.min_target_distance: is an evaluation field, which training does not "
        "read: every arm would train the same policy; a sweep varies what is trained (an "
        "evaluation-only study is not a training sweep)",
    ),
    (
        "a YAML set",
        "  critic.topology: !!set {unified, per_branch}\n",
        "vary.critic.topology: is a set (YAML !!set), which has no order; give the values as a "
        "list, e.g. [a, b]: their order decides the baseline (the first) and the direction of "
        "the comparison",
    ),
    (
        "a flow mapping",
        "  critic.topology: {unified, per_branch}\n",
        "vary.critic.topology: is a mapping ({a, b} in YAML is a mapping with null values), not "
        "a list; give the values as a list, e.g. [a, b]: their order decides the baseline (the "
        "first) and the direction of the comparison",
    ),
    (
        "more runs than a sweep plans",
        "  critic.topology: [unified, per_branch, multi_head]\n",
        f"seeds: 3 values x 1000 seeds is 3000 runs; a sweep plans at most {MAX_RUNS}",
    ),
]


def _expected(message: str, sweep: Path) -> str:
    """The message with the config hash the first value resolves to filled in."""
    if "{h" not in message:
        return message.replace("{dir}", str(sweep.parent))
    spec = RunSpec.model_validate(
        {
            **load_sweep(sweep).base,
            "seed": 1,
            "robot": {"mjcf": str(sweep.parent / "a.xml")},
        }
    )
    digest = config_hash(resolve(spec, base_dir=sweep.parent))
    return message.format(h=digest[:12], h8=digest[:8])


@pytest.mark.parametrize(("case", "vary", "message"), CASES, ids=[c[0] for c in CASES])
def test_plan_refuses_a_design_that_cannot_mean_anything(
    tmp_path: Path, case: str, vary: str, message: str
) -> None:
    sweep = _sweep(tmp_path, vary)
    if case == "more runs than a sweep plans":
        sweep.write_text(sweep.read_text().replace("seeds: 2", "seeds: 1000"))
    before = _tree(tmp_path)
    result = ablate("plan", sweep, "--records", tmp_path / "records", "--no-estimate")
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    assert result.stderr == f"ablate: error: {sweep}: {_expected(message, sweep)}\n"
    assert _tree(tmp_path) == before


@pytest.mark.slow
@pytest.mark.parametrize("command", ["launch", "lock"])
@pytest.mark.parametrize(("case", "vary", "message"), CASES[:6], ids=[c[0] for c in CASES[:6]])
def test_launch_and_lock_refuse_it_before_writing(
    tmp_path: Path, command: str, case: str, vary: str, message: str
) -> None:
    sweep = _sweep(tmp_path, vary)
    before = _tree(tmp_path)
    args = (
        ("launch", sweep, "--records", tmp_path / "records", "--allow-dirty")
        if command == "launch"
        else ("lock", sweep)
    )
    result = ablate(*args)
    assert result.returncode == 2, result.stderr
    assert result.stderr == f"ablate: error: {sweep}: {_expected(message, sweep)}\n"
    assert _tree(tmp_path) == before  # no record, no status, no analysis journal, no lock


def test_a_seeds_override_beyond_the_runs_limit_is_refused(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, "  critic.topology: [unified, per_branch, multi_head]\n")
    before = _tree(tmp_path)
    result = ablate("plan", sweep, "--seeds", "700", "--records", tmp_path / "records")
    assert result.returncode == 2
    assert result.stderr == (
        f"ablate: error: --seeds: 3 values x 700 seeds is 2100 runs; a sweep plans at most "
        f"{MAX_RUNS}\n"
    )
    assert _tree(tmp_path) == before


def test_a_seeds_record_is_its_own_resolution(tmp_path: Path) -> None:
    """Each value is resolved once and its seeds derived: every record is the one that
    resolving that seed's spec on its own gives, config and hash."""
    sweep = _sweep(tmp_path, "  critic.topology: [unified, per_branch]\n")
    plan = plan_sweep(load_sweep(sweep), seeds=4)
    assert [r.seed for r in plan.runs] == [1, 2, 3, 4] * 2
    loaded = load_sweep(sweep)
    for run in plan.runs:
        spec = RunSpec.model_validate(
            {**loaded.base, "critic": {**loaded.base["critic"], "topology": run.value}}
            | {"seed": run.seed}
        )
        own = resolve(spec, base_dir=sweep.parent)
        assert run.record.config == own
        assert run.config_hash == config_hash(own) == config_hash(run.record.config)
    assert len({r.config_hash for r in plan.runs}) == len(plan.runs)


@pytest.mark.slow
def test_the_largest_allowed_design_resolves_each_value_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """2 values x 1000 seeds, the most runs a sweep plans (MAX_RUNS): its cost is two
    resolutions, not 2000 (the seconds it takes are docs/record.md's, measured, not asserted)."""
    import ablate.spec.sweep.plan as plan_module

    calls: list[int] = []
    real = plan_module.resolve

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(plan_module, "resolve", counted)
    sweep = _sweep(tmp_path, "  critic.topology: [unified, per_branch]\n")
    sweep.write_text(sweep.read_text().replace("seeds: 2", "seeds: 1000"))
    plan = plan_sweep(load_sweep(sweep))
    assert len(plan.runs) == MAX_RUNS
    assert len(calls) == 2


def test_the_parent_stage_counts_as_a_run(tmp_path: Path) -> None:
    """critic_only (a parent stage, 2 values) at 1000 seeds is 2001 runs: refused, in the
    file and with --seeds (as a fixed design: the shipped one is sequential, whose looks fix
    the seeds)."""
    data = yaml.safe_load((SWEEPS / "critic_only.yaml").read_text())
    data["analysis"].pop("sequential")
    assert data["parent"] is not None and len(next(iter(data["vary"].values()))) == 2
    data["parent"]["spec"] = str(SWEEPS / "parents" / "loco_humanoid.yaml")
    sweep = tmp_path / "staged.yaml"
    sweep.write_text(yaml.safe_dump(data, sort_keys=False))
    before = _tree(tmp_path)
    refused = ablate("plan", sweep, "--seeds", "1000", "--records", tmp_path / "records")
    assert refused.returncode == 2
    assert refused.stderr == (
        "ablate: error: --seeds: 2 values x 1000 seeds + 1 parent is 2001 runs; a sweep plans "
        f"at most {MAX_RUNS}\n"
    )
    assert _tree(tmp_path) == before
    data["seeds"] = 1000
    sweep.write_text(yaml.safe_dump(data, sort_keys=False))
    before = _tree(tmp_path)
    in_file = ablate("plan", sweep, "--records", tmp_path / "records")
    assert in_file.returncode == 2
    assert in_file.stderr == (
        f"ablate: error: {sweep}: seeds: 2 values x 1000 seeds + 1 parent is 2001 runs; a sweep "
        f"plans at most {MAX_RUNS}\n"
    )
    assert _tree(tmp_path) == before
