"""``ablate diff`` / ``show`` on real W&B offline run directories (written by wandb in the test)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.foreign_runs import run_wandb_offline

pytest.importorskip("wandb")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.xdist_group("wandb"),
]  # each offline run starts W&B's service


@pytest.fixture(scope="module")
def wandb_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("wandb")
    return {
        "base": run_wandb_offline(root / "base", '{"seed": 1, "lr": 0.01, "net": {"width": 64}}'),
        "lr": run_wandb_offline(root / "lr", '{"seed": 1, "lr": 0.02, "net": {"width": 64}}'),
        "two": run_wandb_offline(root / "two", '{"seed": 1, "lr": 0.02, "net": {"width": 32}}'),
    }


def test_one_config_value_is_comparable(wandb_runs: dict[str, Path]) -> None:
    done = ablate("diff", wandb_runs["base"], wandb_runs["lr"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert "comparable: exactly one field differs: lr: 0.01 vs 0.02 (wandb)" in done.stdout
    assert "ignored: _wandb: W&B's runtime labels" in done.stdout


def test_two_values_are_refused_naming_both(wandb_runs: dict[str, Path]) -> None:
    done = ablate("diff", wandb_runs["base"], wandb_runs["two"])
    assert done.returncode == 1, done.stdout + done.stderr
    assert "refused: 2 fields differ (wandb): lr, net.width" in done.stdout


def test_show_reads_the_transaction_log(wandb_runs: dict[str, Path]) -> None:
    done = ablate("show", wandb_runs["base"])
    assert done.returncode == 0, done.stderr
    assert "wandb run (a foreign run ablate did not train)" in done.stdout
    assert "seed: seed = 1" in done.stdout
    assert "program: " in done.stdout and "log_wandb.py" in done.stdout
