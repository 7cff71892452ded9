"""`ablate bench train` reports every number it promises (no timing is asserted)."""

from __future__ import annotations

from ablate.learn.bench import bench_train


def test_bench_train_reports_fps_ratios_and_time_fractions() -> None:
    result = bench_train(robot="humanoid", n_envs=4, iterations=1)
    for key in ("unified/fps", "per_branch/fps", "env_steps_per_s", "peer_fps"):
        assert result[key] > 0
    assert result["n_envs"] == 4
    for topology in ("unified", "per_branch"):
        fractions = [result[f"{topology}/frac_{k}"] for k in ("env", "inference", "update")]
        assert all(0 < f < 1 for f in fractions)
        assert sum(fractions) <= 1.001
    assert result["ratio_per_branch_over_unified"] == round(
        result["per_branch/fps"] / result["unified/fps"], 3
    )


def test_bench_train_runs_the_g1_on_its_own_study() -> None:
    # it used to override the humanoid study's robot, whose parent no G1 child can take
    result = bench_train(robot="unitree_g1_23dof", n_envs=4, iterations=1)
    assert result["robot"] == "unitree_g1_23dof" and result["n_envs"] == 4
    assert result["unified/fps"] > 0 and result["per_branch/fps"] > 0
