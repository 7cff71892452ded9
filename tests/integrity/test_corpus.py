"""The adversarial corpus (corpus.yaml): every case one line, its exit code, nothing written.

The CLI runs in this process (typer's runner) with the entry point's own rule: a
``UserError`` is the one line ``ablate: error: ...`` and exit 2; anything else that
escapes is a traceback, and fails the case. One case also runs as a real subprocess.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.helpers import ablate
from tests.integrity.helpers import fabricated_records, run_cli, tree

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
CASES: list[dict[str, Any]] = yaml.safe_load((HERE / "corpus.yaml").read_text())["cases"]

BASE_SWEEP: dict[str, Any] = {
    "name": "corpus",
    "base": {
        "robot": {"name": "humanoid"},
        "budget": {"n_envs": 8, "rollout_steps": 16, "iterations": 3, "checkpoint_every": 3},
        "ppo": {"minibatch_size": 64, "epochs": 2},
    },
    "vary": {"critic.topology": ["unified", "per_branch"]},
    "seeds": 1,
}


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


# --------------------------------------------------------------------------- generators


def _generate(kind: str, path: Path) -> None:
    """Write the sweep file of a generated case to ``path``."""
    text = yaml.safe_dump(BASE_SWEEP, sort_keys=False)
    if kind == "big_yaml":  # 50 MB of unknown keys
        line = "".join(f"  key_{i}: {i}\n" for i in range(1000)).encode()
        with open(path, "wb") as f:
            f.write(text.encode() + b"junk:\n")
            for _ in range(50 * 1024 * 1024 // len(line)):
                f.write(line)
        return
    if kind == "anchor_bomb":  # a few KB that expand to ~10^8 values
        bomb = ["bomb0: &b0 [" + ", ".join(["1"] * 10) + "]"]
        for i in range(1, 9):
            bomb.append(f"bomb{i}: &b{i} [" + ", ".join([f"*b{i - 1}"] * 10) + "]")
        text = text.replace("base:\n", "base:\n" + "".join(f"  {b}\n" for b in bomb), 1)
    elif kind == "deep_nesting":
        text += "extra: " + "{a: " * 100 + "1" + "}" * 100 + "\n"
    elif kind == "many_levels":
        data = _merge(
            BASE_SWEEP, {"base": {"curriculum": {"schedule": "custom", "levels": [{}] * 300}}}
        )
        text = yaml.safe_dump(data, sort_keys=False)
    elif kind == "long_description":
        text += "description: " + "x" * 50_000 + "\n"
    elif kind == "long_name":
        text = text.replace("name: corpus", "name: " + "n" * 300)
    elif kind in ("merge_override", "merge_twice"):  # a budget merged from an anchor
        data = {k: v for k, v in BASE_SWEEP.items() if k != "base"}
        base = {k: v for k, v in BASE_SWEEP["base"].items() if k != "budget"}
        text = yaml.safe_dump(data | {"base": base}, sort_keys=False)
        twice = "    iterations: 4\n" if kind == "merge_twice" else ""
        text = text.replace(
            "base:\n",
            "base:\n  budget:\n    <<: {n_envs: 8, rollout_steps: 16, iterations: 3, "
            "checkpoint_every: 3}\n    iterations: 6\n" + twice,
            1,
        )
    elif kind == "many_values":
        data = dict(BASE_SWEEP, vary={"ppo.gamma": [0.5 + i / 1000 for i in range(101)]})
        text = yaml.safe_dump(data, sort_keys=False)
    else:
        raise AssertionError(f"unknown generator {kind}")
    path.write_text(text)


# --------------------------------------------------------------------------- tampers


def _runs(records: Path) -> list[Path]:
    return sorted(p for p in (records / "critic_only").iterdir() if p.is_dir())


def _eval(run: Path) -> dict[str, Any]:
    return json.loads((run / "eval.json").read_text())


def _tamper(kind: str, case_dir: Path, records: Path, run: Path) -> None:
    from ablate.rundir.binding import seal

    status, evaljson = run / "status.json", run / "eval.json"
    if kind == "truncate_status":
        status.write_bytes(status.read_bytes()[:20])
    elif kind == "list_status":
        status.write_text("[1, 2]")
    elif kind == "string_iteration":
        data = json.loads(status.read_text()) | {"iteration": "three"}
        status.write_text(json.dumps(data))
    elif kind == "nan_status":
        status.write_text(
            status.read_text().replace('"fps"', '"fps": NaN, "x"', 1)
            if '"fps"' in status.read_text()
            else '{"state": "done", "fps": NaN}'
        )
    elif kind == "nan_eval":
        evaljson.write_text(evaljson.read_text().replace("0.5", "NaN", 1))
    elif kind == "string_eval":
        data = _eval(run)
        data["standing"]["validated_reach_rate"] = "high"
        evaljson.write_text(
            json.dumps(seal({k: v for k, v in data.items() if k != "content_sha256"}))
        )
    elif kind == "list_eval":
        evaljson.write_text("[]")
    elif kind == "truncate_eval":
        evaljson.write_bytes(evaljson.read_bytes()[:30])
    elif kind == "delete_status":
        status.unlink()
    elif kind == "flip_eval_mcap":
        data = bytearray((run / "eval.mcap").read_bytes())
        data[len(data) // 2] ^= 0xFF
        (run / "eval.mcap").write_bytes(bytes(data))
    elif kind == "empty_dir":
        (case_dir / "empty").mkdir()
    elif kind == "outside_run":  # a planted copy of a run outside the records dir
        shutil.copytree(run, case_dir / "outside" / "x")
    elif kind == "record_symlink":
        outside = case_dir / "elsewhere.json"
        shutil.copy(run / "record.json", outside)
        (run / "record.json").unlink()
        (run / "record.json").symlink_to(outside)
        (case_dir / "empty").mkdir()
    elif kind == "dangling_telemetry":
        (run / "telemetry.mcap").unlink()
        (run / "telemetry.mcap").symlink_to(case_dir / "outside-telemetry.mcap")
    elif kind == "checkpoints_symlink":
        target = case_dir / "outside-checkpoints"
        shutil.move(str(run / "checkpoints"), target)
        (run / "checkpoints").symlink_to(target)
    elif kind == "eval_symlink":
        shutil.move(str(evaljson), case_dir / "outside-eval.json")
        evaljson.symlink_to(case_dir / "outside-eval.json")
    else:
        raise AssertionError(f"unknown setup {kind}")


# --------------------------------------------------------------------------- running a case


@pytest.fixture(scope="module")
def fabricated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return fabricated_records(tmp_path_factory.mktemp("fabricated") / "records")


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_corpus_case(case: dict[str, Any], fabricated: Path, tmp_path: Path) -> None:
    records = tmp_path / "records"
    shutil.copytree(fabricated, records, symlinks=True)
    run = _runs(records)[0]
    sweep = tmp_path / "sweep.yaml"
    if "generate" in case:
        _generate(case["generate"], sweep)
    else:
        sweep.write_text(yaml.safe_dump(_merge(BASE_SWEEP, case.get("sweep", {}))))
    if "setup" in case:
        _tamper(case["setup"], tmp_path, records, run)
    subs = {"$SWEEP": str(sweep), "$RECORDS": str(records), "$RUN": str(run), "$TMP": str(tmp_path)}

    def sub(arg: str) -> str:
        for key, value in subs.items():
            arg = arg.replace(key, value)
        return arg

    args = [sub(str(a)) for a in case["args"]]
    before = tree(tmp_path)
    started = time.perf_counter()
    code, out, err = run_cli(args)
    seconds = time.perf_counter() - started
    assert code == case["exit"], f"{args}: exit {code}\nstdout: {out[-2000:]}\nstderr: {err}"
    where = err if case["exit"] == 2 else out
    assert case["message"] in where, f"{args}: {case['message']!r} not in\n{where[-2000:]}"
    if case["exit"] == 2:
        assert err.count("\n") == 1 and err.startswith("ablate: error: "), err
    assert tree(tmp_path) == before, f"{args} changed files under {tmp_path}"
    if case.get("generate") == "big_yaml":  # refused by its size, not after parsing 50 MB
        print(f"50 MB YAML refused in {seconds:.3f} s")


def test_a_corpus_case_through_the_real_entry_point(tmp_path: Path) -> None:
    """The in-process runner above maps errors as ``python -m ablate`` does: check one for real."""
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump(BASE_SWEEP))
    result = ablate("plan", sweep, "--set", "budget.iterations=1e29", timeout=120)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith("ablate: error: --set: budget.iterations: input should be")
    assert result.stderr.count("\n") == 1
