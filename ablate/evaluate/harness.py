"""The standardized evaluation of one trained run: eval.json and eval.mcap.

``evaluate_run(run_dir, modes)`` loads the run's final policy, builds the task from the
record's evaluation protocol (``LocoManipBatchEnv(..., protocol_mode=mode)``: the
protocol's seed, support and target rules, no curriculum), steps it
``protocol.steps_per_mode`` times with deterministic actions, and accounts every step
with :class:`ablate.evaluate.metrics.ModeAccumulator`.

Matched targets: the env draws every target from its own random stream, seeded by the
protocol alone, and each target consumes the same draws whatever the policy does. So
the i-th target of every policy is the i-th candidate of one sequence (pushed, like any
target, to at least ``min_target_distance`` from the end-effector where it was).
``target_sequence_sha256`` hashes that candidate sequence, as many candidates as the
protocol can ever use (one per step, plus the first), so it is the same number for
every policy evaluated under one protocol, and anyone can recompute it.
"""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ablate.errors import UserError
from ablate.evaluate import metrics
from ablate.io import RunDir, check_writable, json_bytes, write_files
from ablate.numerics import numerics_platform
from ablate.rundir.protocol import EVAL_SCHEMA_VERSION, protocol_dict, protocol_hash
from ablate.spec.record import read_record

EVAL_TOPIC = "/eval/step"


def candidate_targets(env: Any, count: int) -> np.ndarray:
    """The first ``count`` targets (count, 3) the env's protocol stream yields, before any push.

    Drawn from a copy of the env's target generator taken before its first reset, by the
    env's own sampler with the end-effector placed far outside the workspace (so the
    minimum-distance push never applies).
    """
    from ablate.sim.reaching import sample_targets

    rng = copy.deepcopy(env._rng_target)  # the env's stream, untouched
    far = np.full((1, 3), 1e3)
    target = env.task_level.target
    azimuth = env.task_level.azimuth
    return np.concatenate([sample_targets(rng, far, target, azimuth) for _ in range(count)], axis=0)


EVAL_SCHEMA = {
    "title": "ablate.eval.step",
    "type": "object",
    "properties": {
        "mode": {"enum": ["standing", "walking"]},
        "env": {"type": "integer", "minimum": 0},
        "step": {"type": "integer", "minimum": 0},
        "ee_body": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "target_body": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 3,
            "maxItems": 3,
        },
        "base_pos": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "joint_pos": {"type": "array", "items": {"type": "number"}},
        "outcome": {"enum": list(metrics.OUTCOME_NAMES.values())},
    },
    "required": [
        "mode",
        "env",
        "step",
        "ee_body",
        "target_body",
        "base_pos",
        "joint_pos",
        "outcome",
    ],
    "additionalProperties": False,
}


class _McapLog:
    """One JSON message per env and step on ``/eval/step`` (fields: ``EVAL_SCHEMA``).

    Log times are the simulation clock (``ablate.learn.telemetry.sim_time_ns``): the
    modes follow one another, so step ``k`` of a mode that starts ``start_s`` simulated
    seconds in is logged at ``start_s + (k + 1) * policy_dt``; equal evaluations give equal
    bytes. NaN and infinity are refused, naming the mode, step and env.
    """

    def __init__(self) -> None:
        import io

        from mcap.writer import Writer

        self.buf = io.BytesIO()
        self.writer = Writer(self.buf)
        self.writer.start(profile="", library="ablate")
        sid = self.writer.register_schema(
            "ablate.eval.step", "jsonschema", json.dumps(EVAL_SCHEMA, sort_keys=True).encode()
        )
        self.channel = self.writer.register_channel(EVAL_TOPIC, "json", sid)
        self.start_s = 0.0  # where the mode being logged starts on the simulation clock

    def add(self, row: dict[str, Any], sim_seconds: float) -> None:
        from ablate.learn.telemetry import sim_time_ns

        try:
            data = json.dumps(row, allow_nan=False).encode()
        except ValueError:
            raise ValueError(
                f"eval.mcap: {row['mode']} step {row['step']} env {row['env']} holds NaN or "
                "infinity; refusing to write invalid JSON"
            ) from None
        stamp = sim_time_ns(sim_seconds)
        self.writer.add_message(self.channel, log_time=stamp, publish_time=stamp, data=data)

    def finish(self) -> bytes:
        self.writer.finish()
        return self.buf.getvalue()


def evaluate_mode(
    config: Any,
    policy: Any,
    mode: Literal["standing", "walking"],
    log: _McapLog | None = None,
    frames: list[tuple[str, np.ndarray]] | None = None,
    n_frames: int = 8,
) -> dict[str, Any]:
    """Run one protocol mode; returns its eval.json section.

    ``log`` receives every step (eval.mcap); ``frames``, when given, receives ``n_frames``
    rendered images of env 0, evenly spread over the mode.
    """
    from ablate.sim.batch_env import LocoManipBatchEnv
    from ablate.sim.frame import gather

    protocol = config.evaluation
    env = LocoManipBatchEnv(config, seed=protocol.seed, protocol_mode=mode)
    n = env.num_envs
    steps = protocol.steps_per_mode
    candidates = candidate_targets(env, steps * n + n)
    acc = metrics.ModeAccumulator(
        mode,
        metrics.ReachCriteria.from_protocol(protocol),
        n,
        window_steps=config.derived.tracking_window_steps,
    )
    a_loco = env.applied_dims["loco"]
    obs: Any = env.reset()
    env.reset_counters()
    acc.spawn(np.arange(n))
    truncated_targets = 0
    render_every = max(1, steps // n_frames) if frames is not None else 0
    renderer = _Renderer(env) if frames is not None else None
    for k in range(steps):
        target = env.target_body.copy()
        spawn_ee = env.ee_at_spawn.copy()
        since = env.steps_since_spawn + 1
        actions = policy(obs)
        obs, _, dones, infos = env.step(actions)
        truncated = env.truncated & dones
        # a diverged simulation is reset by the env and counted there, not as a fall
        diverged = np.array([bool(info.get("diverged")) for info in infos])
        fell = dones & ~truncated & ~diverged
        ee = env.ee_pos_body
        frame = gather(env.sim, env.b, slice(None), env.free_qadr, env.free_dadr)
        velocity = np.concatenate([frame.lin_vel[:, :2], frame.ang_vel[:, 2:3]], axis=1)
        outcome = acc.step(
            np.linalg.norm(ee - target, axis=1),
            np.linalg.norm(ee - spawn_ee, axis=1),
            since,
            fell,
            env.last_applied_actions[:, a_loco:],
            command=env.commands if mode == "walking" else None,
            base_velocity=velocity if mode == "walking" else None,
            # a done env is reset inside the step: its velocity and command are the new episode's
            episode_started=dones,
        )
        # A target open when its episode's time limit (or a divergence) resets the env ends uncounted.
        cut = (truncated | diverged) & (outcome == metrics.NONE)
        truncated_targets += int(cut.sum())
        acc.close(np.flatnonzero(cut))
        acc.spawn(np.flatnonzero((outcome != metrics.NONE) | dones))
        if log is not None:
            joints = env.b.qpos[:, env.joint_qadr]
            sim_seconds = log.start_s + (k + 1) * config.derived.policy_dt
            for i in range(n):
                log.add(
                    {
                        "mode": mode,
                        "env": i,
                        "step": k,
                        "ee_body": ee[i].tolist(),
                        "target_body": target[i].tolist(),
                        "base_pos": frame.base_pos[i].tolist(),
                        "joint_pos": joints[i].tolist(),
                        "outcome": metrics.OUTCOME_NAMES[int(outcome[i])],
                    },
                    sim_seconds,
                )
        if renderer is not None and frames is not None and k % render_every == 0:
            frames.append((f"{mode} step {k}", renderer.render(mode)))
    if log is not None:
        log.start_s += steps * config.derived.policy_dt
    result = acc.result()
    result["targets_cut_by_episode_end"] = truncated_targets
    result["env_counters"] = {k: int(v) for k, v in env.counters.items()}
    result["target_sequence_sha256"] = metrics.target_sequence_sha256(candidates)
    result["candidate_targets"] = int(candidates.shape[0])
    env.close()
    return result


class _Renderer:
    """Offscreen frames of env 0 through MuJoCo's renderer (EGL/OSMesa as MUJOCO_GL says)."""

    def __init__(self, env: Any, width: int = 320, height: int = 240) -> None:
        import mujoco

        self.env = env
        self.mujoco = mujoco
        self.model = env.sim.model
        try:
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as exc:
            raise UserError(
                f"--render needs an OpenGL backend and none could be created ({exc}); on a machine "
                "without a GPU: apt-get install libosmesa6 and set MUJOCO_GL=osmesa"
            ) from None
        self.data = mujoco.MjData(self.model)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = 2.2
        self.camera.elevation = -15.0
        self.camera.azimuth = 150.0

    def render(self, mode: str) -> np.ndarray:
        from ablate.sim.frame import gather

        env, mj = self.env, self.mujoco
        env.batch.get_data(0, self.data)
        frame = gather(env.sim, env.b, np.array([0]), env.free_qadr, env.free_dadr)
        target_world = frame.shoulder_world[0] + frame.base_rot[0] @ env.target_body[0]
        self.data.mocap_pos[env.sim.target_mocap] = target_world
        mj.mj_forward(self.model, self.data)
        self.camera.lookat[:] = frame.base_pos[0]
        self.renderer.update_scene(self.data, self.camera)
        return self.renderer.render().copy()


def _strip_png(frames: list[tuple[str, np.ndarray]]) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(frames), figsize=(2.4 * len(frames), 2.0), squeeze=False)
    for ax, (title, img) in zip(axes[0], frames, strict=True):
        ax.imshow(img)
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    fig.tight_layout(pad=0.1)
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def evaluate_run(
    run_dir: Path, modes: tuple[str, ...] | None = None, *, render: bool = False
) -> dict[str, Any]:
    """Evaluate a done run under its record's protocol; writes eval.json, eval.mcap (and eval_render.png)."""
    import torch

    from ablate.learn.policy import load_policy
    from ablate.rundir.binding import seal
    from ablate.rundir.verify import verify_done

    run = RunDir(Path(run_dir))
    run.output(run.path)  # no '..': eval writes only inside the run directory
    run.check_links()
    record = read_record(run.record)
    verdict = verify_done(run)
    if not verdict.ok:
        if verdict.state == "corrupt":
            raise UserError(
                f"is marked done but does not verify ({verdict.problem}); relaunch to rerun it",
                file=str(run.path),
            )
        from ablate.spec.stage import pending_stage, waiting_line

        t = pending_stage(record.config)
        if t is not None and verdict.state == "planned":
            raise UserError(waiting_line(run.records_dir, record, t), file=str(run.path))
        if verdict.state == "unreadable":
            raise UserError(f"cannot be verified: {verdict.problem}", file=str(run.path))
        raise UserError(f"run is {verdict.state}, not done; train it first", file=str(run.path))
    config = record.config
    protocol = config.evaluation
    modes = tuple(modes or protocol.modes)
    unknown = [m for m in modes if m not in ("standing", "walking")]
    if unknown:
        raise UserError(f"unknown mode {unknown[0]!r}; allowed: standing, walking", field="--mode")
    # a read-only disk or a missing permission is said now, not after the evaluation's work
    check_writable(run.path, doing="write eval.json and eval.mcap into the run directory")
    torch.set_num_threads(1)
    policy = load_policy(run.path)
    log = _McapLog()
    frames: list[tuple[str, np.ndarray]] | None = [] if render else None
    out: dict[str, Any] = {
        "schema_version": EVAL_SCHEMA_VERSION,
        "run_id": record.run_id,
        "config_hash": record.config_hash,
        # the checkpoint the manifest binds (verified above): the policy loaded below
        "checkpoint_sha256": verdict.final_checkpoint_sha256,
        "protocol_hash": protocol_hash(protocol),
        "protocol": protocol_dict(protocol),
        "modes": list(modes),
        # the bits of every metric below are this platform's (ablate.numerics)
        "numerics": numerics_platform(),
    }
    for mode in modes:
        out[mode] = evaluate_mode(config, policy, mode, log, frames, max(2, 8 // len(modes)))  # type: ignore[arg-type]
    # Every mode draws from the same protocol stream; one hash covers the sequence.
    hashes = {out[m]["target_sequence_sha256"] for m in modes}
    out["target_sequence_sha256"] = hashes.pop() if len(hashes) == 1 else sorted(hashes)
    mcap = log.finish()
    out["eval_mcap_sha256"] = hashlib.sha256(mcap).hexdigest()
    files = {run.eval_mcap.name: mcap}
    if frames:
        files["eval_render.png"] = _strip_png(frames)
        out["render"] = "eval_render.png"
    # sealed: run id, config hash, checkpoint and protocol hashes bind it to this run, and
    # content_sha256 covers every metric (ablate.rundir.binding.check_eval verifies)
    out = seal(out)
    files[run.eval_json.name] = json_bytes(out)
    for name in files:
        run.output(run.path / name)
    # as a set: a full disk leaves the run's earlier evaluation as it was; eval.json, which
    # binds the others, goes in last
    write_files(run.path, files)
    return out


def current_eval(run_dir: Path) -> dict[str, Any] | None:
    """The run's eval.json when it verifies as the evaluation of this run's checkpoint under
    its record's protocol and modes; None when there is none or it does not verify (then it is
    evaluated again). The evaluation is deterministic: recomputing a verified one gives the
    same bytes, so ``ablate eval`` after a launch by looks, which evaluated each look, does not."""
    from ablate.rundir.binding import verified_eval
    from ablate.rundir.verify import state_of

    run = RunDir(Path(run_dir))
    try:
        data = verified_eval(run, state_of(run))
    except UserError:
        return None
    if data is None:
        return None
    modes = list(read_record(run.record).config.evaluation.modes)
    return data if data.get("modes") == modes and "render" not in data else None


def eval_line(name: str, out: dict[str, Any], path: Path) -> str:
    """One line of ``ablate eval`` for the run ``name`` whose eval.json (``out``) is at ``path``:
    per mode the validated reaches (and rate) and falls."""
    parts = []
    for m in out["modes"]:
        r = out[m]
        vrr = r["validated_reach_rate"]
        parts.append(
            f"{m}: validated {r['validated']}/{r['targets']} "
            f"({'n/a' if vrr is None else f'{100 * vrr:.1f}%'}), falls {r['falls']}"
        )
    return f"{name}: " + "; ".join(parts) + f" -> {path}"
