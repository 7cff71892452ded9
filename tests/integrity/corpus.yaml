# Adversarial inputs, run as a user runs them (the CLI), each with the exit code it must
# give, a fragment of the one line it must print (stderr for exit 2, stdout otherwise),
# and nothing changed under the case's folder (a tree snapshot before and after).
#
# Placeholders: $SWEEP a small valid sweep (sweep: merges into it, generate: rewrites it),
# $RECORDS a records dir holding a fabricated, verified sweep critic_only (3 + 3 done and
# evaluated runs), $RUN one of its runs, $OTHER a run of the other arm, $TMP the case folder.
# setup: names a tamper of tests/integrity/test_corpus.py applied before the snapshot.

cases:
  # ---------------------------------------------------------------- numbers via --set
  - {name: nan via --set, args: [plan, $SWEEP, --set, ppo.clip_range=.nan, --records, $RECORDS], exit: 2, message: "ppo.clip_range: input should be a finite number"}
  - {name: inf via --set, args: [plan, $SWEEP, --set, optimizer.learning_rate=.inf, --records, $RECORDS], exit: 2, message: "optimizer.learning_rate: input should be a finite number"}
  - {name: 1e309 via --set, args: [plan, $SWEEP, --set, support.height_stiffness=1e309, --records, $RECORDS], exit: 2, message: "support.height_stiffness: input should be a finite number"}
  - {name: gamma nan via --set, args: [plan, $SWEEP, --set, ppo.gamma=.nan, --records, $RECORDS], exit: 2, message: "ppo.gamma: input should be a finite number"}
  - {name: 1e308 duration, args: [plan, $SWEEP, --set, budget.episode_length_s=1e308, --records, $RECORDS], exit: 2, message: "budget.episode_length_s: input should be less than or equal to 86400"}
  - {name: iterations 1e29, args: [plan, $SWEEP, --set, budget.iterations=1e29, --records, $RECORDS], exit: 2, message: "budget.iterations: input should be a valid integer"}
  - {name: iterations beyond bound, args: [plan, $SWEEP, --set, budget.iterations=100000000000, --records, $RECORDS], exit: 2, message: "budget.iterations: input should be less than or equal to 10000000"}
  - {name: n_envs 99999999999999, args: [plan, $SWEEP, --set, budget.n_envs=99999999999999, --records, $RECORDS], exit: 2, message: "budget.n_envs: input should be less than or equal to 65536"}
  - {name: n_envs true, args: [plan, $SWEEP, --set, budget.n_envs=true, --records, $RECORDS], exit: 2, message: "budget.n_envs: must be a number, not a boolean"}
  - {name: rollout_steps beyond bound, args: [plan, $SWEEP, --set, budget.rollout_steps=10000000, --records, $RECORDS], exit: 2, message: "budget.rollout_steps: input should be less than or equal to 1000000"}
  - {name: minibatch beyond bound, args: [plan, $SWEEP, --set, ppo.minibatch_size=1000000000000, --records, $RECORDS], exit: 2, message: "ppo.minibatch_size: input should be less than or equal to"}
  - {name: epochs beyond bound, args: [plan, $SWEEP, --set, ppo.epochs=100000, --records, $RECORDS], exit: 2, message: "ppo.epochs: input should be less than or equal to 1000"}
  - {name: hidden layer beyond bound, args: [plan, $SWEEP, --set, "actor.network.hidden=[256, 100000000]", --records, $RECORDS], exit: 2, message: "actor.network.hidden: input should be less than or equal to 65536"}
  - {name: timeout steps beyond bound, args: [plan, $SWEEP, --set, evaluation.timeout_steps=1000000000, --records, $RECORDS], exit: 2, message: "evaluation.timeout_steps: input should be less than or equal to 1000000"}
  - {name: eval steps 1e12, args: [plan, $SWEEP, --set, evaluation.steps_per_mode=1000000000000, --records, $RECORDS], exit: 2, message: "evaluation.steps_per_mode: input should be less than or equal to 10000000"}
  - {name: negative eval seed, args: [plan, $SWEEP, --set, evaluation.seed=-1, --records, $RECORDS], exit: 2, message: "evaluation.seed: input should be greater than or equal to 0"}
  - {name: bool reward weight via --set, args: [plan, $SWEEP, --set, rewards.loco.vx=true, --records, $RECORDS], exit: 2, message: "must be a number, not a boolean"}
  - {name: unknown reward term via --set, args: [plan, $SWEEP, --set, rewards.loco.speed=1.0, --records, $RECORDS], exit: 2, message: "rewards.loco.speed: unknown loco reward term 'speed'; allowed: action_rate, alive, ang_vel_xy"}
  - {name: unknown observation term via --set, args: [plan, $SWEEP, --set, "observations.arm=[ee_pos, hand_speed]", --records, $RECORDS], exit: 2, message: "observations.arm[1]: unknown observation term 'hand_speed'; allowed: arm_joint_pos, arm_joint_vel"}
  - {name: --seeds huge, args: [plan, $SWEEP, --seeds, "100000000", --records, $RECORDS], exit: 2, message: "--seeds: must be 1 to 1000"}

  # ---------------------------------------------------------------- numbers in YAML
  - {name: yaml true as int, sweep: {base: {budget: {iterations: true}}}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "base.budget.iterations: must be a number, not a boolean"}
  - {name: yaml nan, sweep: {base: {ppo: {clip_range: .nan}}}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "base.ppo.clip_range: input should be a finite number"}
  - {name: yaml inf reward, sweep: {base: {rewards: {arm: {distance: .inf}}}}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "base.rewards.arm.distance: input should be a finite number"}
  - {name: yaml 1e309 level threshold, sweep: {base: {curriculum: {schedule: custom, levels: [{pos_threshold: 1.0e+309}]}}}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "input should be a finite number"}
  - {name: yaml 1e308 duration, sweep: {base: {budget: {episode_length_s: 1.0e+308}}}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "base.budget.episode_length_s: input should be less than or equal to 86400"}
  - {name: yaml bool in seeds, sweep: {seeds: [true, 2]}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "seeds: must be a number, not a boolean"}
  - {name: seed beyond 32 bits, sweep: {seeds: [1099511627776]}, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "seeds[0]: seed 1099511627776 is out of range"}
  - {name: too many curriculum levels, generate: many_levels, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "base.curriculum.levels: tuple should have at most 256 items"}

  # ---------------------------------------------------------------- sizes and names
  - {name: 50 MB yaml refused by size, generate: big_yaml, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "a sweep YAML file is at most 262,144 bytes"}
  - {name: anchors that expand, generate: anchor_bomb, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "expands (anchors and aliases followed) to more than 100,000 values"}
  - {name: nesting too deep, generate: deep_nesting, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "nests more than 32 levels deep"}
  - {name: 50 KB description, generate: long_description, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "description: string should have at most 4000 characters"}
  - {name: sweep name too long for the file system, generate: long_name, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "name: string should have at most 100 characters"}
  - {name: sweep name too long at launch, generate: long_name, args: [launch, $SWEEP, --records, $RECORDS, --allow-dirty], exit: 2, message: "name: string should have at most 100 characters"}
  - {name: yaml merge key overridden, generate: merge_override, args: [plan, $SWEEP, --no-estimate], exit: 0, message: "varied: critic.topology"}
  - {name: yaml key twice beside a merge key, generate: merge_twice, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "key 'iterations' is given twice"}
  - {name: a device as the sweep, args: [plan, /dev/null, --records, $RECORDS], exit: 2, message: "/dev/null: is a character device; a sweep YAML file is a regular file"}
  - {name: a directory as the sweep, args: [plan, $TMP, --records, $RECORDS], exit: 2, message: "is a directory; a sweep YAML file is a regular file"}
  - {name: too many values, generate: many_values, args: [plan, $SWEEP, --records, $RECORDS], exit: 2, message: "has 101 values; a sweep varies one field over at most 100"}

  # ---------------------------------------------------------------- broken status.json / eval.json
  - {name: truncated status.json (report), setup: truncate_status, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "status.json: is not a readable status.json"}
  - {name: truncated status.json (status), setup: truncate_status, args: [status, critic_only, --records, $RECORDS], exit: 1, message: "corrupt"}
  - {name: non-object status.json, setup: list_status, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "status.json: is not a JSON object (got list)"}
  - {name: string iteration in status.json, setup: string_iteration, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "status.json: iteration: is 'three'"}
  - {name: NaN in status.json, setup: nan_status, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "status.json: is not a readable status.json (NaN is not a number JSON allows)"}
  - {name: NaN metric in eval.json, setup: nan_eval, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "eval.json: is not a readable eval.json (NaN is not a number JSON allows)"}
  - {name: string metric in eval.json, setup: string_eval, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "eval.json: standing.validated_reach_rate: is 'high'; allowed: a number or null"}
  - {name: non-object eval.json, setup: list_eval, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "eval.json: is not a JSON object (got list)"}
  - {name: truncated eval.json, setup: truncate_eval, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "eval.json: is not a readable eval.json"}

  - {name: status.json deleted (status), setup: delete_status, args: [status, critic_only, --records, $RECORDS], exit: 1, message: "5/6 done, 1 missing"}
  - {name: status.json deleted (check), setup: delete_status, args: [check, --sweeps-dir, $RECORDS, --records, $RECORDS], exit: 1, message: "status.json: is missing"}
  - {name: corrupt eval.mcap (status), setup: flip_eval_mcap, args: [status, critic_only, --records, $RECORDS], exit: 1, message: "1 with a corrupt eval"}
  - {name: corrupt eval.mcap (check), setup: flip_eval_mcap, args: [check, --sweeps-dir, $RECORDS, --records, $RECORDS], exit: 1, message: "eval.mcap: has sha256"}

  # ---------------------------------------------------------------- check --records on what is not a records dir
  - {name: check records that do not exist, setup: empty_dir, args: [check, --sweeps-dir, $TMP/empty, --records, $TMP/nowhere], exit: 2, message: "nowhere: no such folder; give the records dir"}
  - {name: check records that are a file, setup: empty_dir, args: [check, --sweeps-dir, $TMP/empty, --records, $SWEEP], exit: 2, message: "sweep.yaml: is a file, not a records dir"}
  - {name: check records that hold no run, setup: empty_dir, args: [check, --sweeps-dir, $TMP/empty, --records, $TMP/empty], exit: 2, message: "empty: holds no run directory"}
  - {name: check a sweep folder as records, setup: empty_dir, args: [check, --sweeps-dir, $TMP/empty, --records, $RECORDS/critic_only], exit: 2, message: "is one sweep's folder; give the records dir above it"}

  # ---------------------------------------------------------------- paths
  - {name: eval through .. out of the records dir, setup: outside_run, args: [eval, $RUN/../../../outside/x, --records, $RECORDS], exit: 2, message: "contains '..'"}
  - {name: record.json symlinked from outside (check), setup: record_symlink, args: [check, --sweeps-dir, $TMP/empty, --records, $RECORDS], exit: 1, message: "record.json: is a symbolic link"}
  - {name: record.json symlinked from outside (report), setup: record_symlink, args: [report, critic_only, --records, $RECORDS], exit: 2, message: "record.json: is a symbolic link"}
  - {name: dangling telemetry symlink (train), setup: dangling_telemetry, args: [train, $RUN], exit: 2, message: "telemetry.mcap: is a symbolic link (to"}
  - {name: checkpoints symlink (train), setup: checkpoints_symlink, args: [train, $RUN], exit: 2, message: "checkpoints: is a symbolic link (to"}
  - {name: eval.json symlink (eval), setup: eval_symlink, args: [eval, $RUN, --records, $RECORDS], exit: 2, message: "eval.json: is a symbolic link"}

  # ---------------------------------------------------------------- train on a run someone holds or finished
  - {name: train a done run, args: [train, $RUN], exit: 2, message: "is done and its files verify; nothing to train. `ablate train --force`"}

  # ---------------------------------------------------------------- foreign runs (docs/trainers/)
  - {name: import a folder no adapter reads, args: [import, $TMP, $TMP, --sweep, x, --records, $TMP/r, --metric, "a:last"], exit: 2, message: "is no run directory any adapter recognises"}
  - {name: import ablate's own runs, args: [import, $RUN, $OTHER, --sweep, x, --records, $TMP/r, --metric, "a:last"], exit: 2, message: "holds a record.json: it is a run of ablate or one already imported"}
  - {name: import a metric without reduction, args: [import, $RUN, $OTHER, --sweep, x, --records, $TMP/r, --metric, Train/mean_reward], exit: 2, message: "--metric: is 'Train/mean_reward'; a TensorBoard metric is TAG:REDUCTION"}
  - {name: import a json metric outside the run, args: [import, $RUN, $OTHER, --sweep, x, --records, $TMP/r, --metric-json, "../eval.json:a"], exit: 2, message: "--metric-json: is '../eval.json:a'; a JSON metric is FILE:KEY"}
  - {name: import with a bad sweep name, args: [import, $RUN, $OTHER, --sweep, "../x", --records, $TMP/r, --metric, "a:last"], exit: 2, message: "--sweep: is '../x'; a sweep name is letters"}
  - {name: diff ablate's run and a folder no adapter reads, args: [diff, $RUN, $TMP], exit: 2, message: "is no run directory any adapter recognises"}
