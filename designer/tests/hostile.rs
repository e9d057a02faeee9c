//! Hostile and careless input, one test per defect of issue 15: every command spawned with a
//! time limit, so that a hang fails its test instead of stalling the suite, and every refusal
//! checked to be a clear message with a non-zero exit, never a panic.
//!
//! Where each item is tested:
//!
//! | item | defect | test |
//! |---|---|---|
//! | 1 | a bearing perturbation that cannot be drawn hung | [`item_01_bearing_perturbations_are_checked_and_never_hang`] |
//! | 2 | regions `outside` each other hung `evaluate` and `replay` | [`item_02_outside_cycles_are_refused`] |
//! | 3 | a client resetting the connection ended `sim-serve` | [`item_03_a_reset_client_does_not_end_sim_serve`] |
//! | 4 | a trickling client held `sim-serve` past its join timeout | [`item_04_a_trickling_client_cannot_hold_the_join_phase`] |
//! | 5 | a runtime that cannot write its status kept running | `runtime/tests/robot_binary.rs::a_status_that_cannot_be_written_stops_the_robot`, `swarm_cli.rs::hostile_robots_are_stopped_and_their_text_made_printable` |
//! | 6 | HTML injection in `report.html` | [`item_06_and_11_reports_escape_names_and_take_model_paths`] |
//! | 7 | special files replaced by a rename | [`item_07_special_files_are_written_to_not_replaced`] |
//! | 8 | an empty tracking file scored the maximum | [`item_08_empty_or_truncated_tracking_files_are_errors`] |
//! | 9 | ssh option injection through the robots file | [`item_09_robot_users_and_hosts_cannot_be_ssh_options`] |
//! | 10 | R code injection through `irace export` | [`item_10_names_that_would_inject_r_are_refused`] |
//! | 11 | `report` failed on a model given as a path | [`item_06_and_11_reports_escape_names_and_take_model_paths`] |
//! | 12 | panics and aborts on absurd numbers | [`item_12_absurd_numbers_are_refused_at_parse_time`] |
//! | 13 | nonsense accepted silently | [`item_13_nonsense_in_files_is_refused`] |
//! | 14 | rough edges (repeated chains, timeouts, raw status text, signals) | [`item_14_messages_say_what_happened_once`], `swarm_cli.rs::hostile_robots_are_stopped_and_their_text_made_printable`, `robot_binary.rs::every_terminating_signal_stops_the_wheels` |
//! | 15 | wheel factor, `--i2c none` reasons, `selftest --i2c none` | `hal/src/epuck/base.rs::wheel_speeds_become_truncated_clamped_steps`, `robot_binary.rs::a_bare_epuck_is_told_why_and_tested_as_bare` |
//! | 16 | a killed runtime left the wheels turning | `robot_binary.rs::stop_wheels_stops_a_base_left_turning`, `swarm_cli.rs::hostile_robots_are_stopped_and_their_text_made_printable` |
//! | 17 | `run` could not show what it senses and does | `robot_binary.rs::steps_are_logged_for_the_bench` |
//!
//! Found by a later probe of the binaries (issue 17's session):
//!
//! | defect | test |
//! |---|---|
//! | a copied design directory counted twice in `report`; a missing controller vanished silently | [`reports_refuse_a_result_held_twice_and_say_which_controller_is_missing`] |
//! | Slurm scripts ran their paths as shell code | `experiment_cli.rs::a_slurm_array_task_runs_one_design_and_the_merge_step_reports` |
//! | a short beacon in a trace panicked `replay` | `designer/src/view/replay.rs::bad_traces_are_refused_naming_the_line` |
//! | a huge objective constant or a start area beyond the walls failed late | `sim-hal/tests/missions.rs::mission_files_with_mistakes_are_refused_with_their_place` |
//!
//! Found by a third probe (issue 13's session):
//!
//! | defect | test |
//! |---|---|
//! | `controller show --svg`, `replay -o`, `convert` and `import` wrote over their own input | [`outputs_never_replace_the_file_they_read`] |
//! | `/dev/zero` as a tracking file or a checkpoint was read up to 4 GiB first | [`binary_files_are_refused_from_their_first_bytes`] |
//! | `epuck-runtime` took the last of a repeated option: `--backend null --backend epuck` ran the robot; a missing controller was called an unknown extension | [`repeated_runtime_options_are_refused`] |
//! | `report` took results of another budget, seed or evaluation count, or of unknown models | [`reports_refuse_results_the_plan_would_not_have_written`] |
//! | beacons that never speak, switch before they start or stand outside the arena; durations between steps; lists too long; a beacon start the mission cannot draw | [`missions_and_tracked_runs_that_cannot_be_are_refused`] |
//! | `--engine argos` took a pseudo-reality renamed `design` for the design model | [`a_renamed_pseudo_reality_is_not_the_design_model_for_argos`] |
//! | a trace cut short was replayed without a word; a header of 1e15 steps was taken | `designer/src/view/replay.rs::bad_traces_are_refused_naming_the_line` |
//!
//! Left from the third probe, fixed in a later session:
//!
//! | defect | test |
//! |---|---|
//! | `controller show --svg out.png` wrote SVG under a PNG's name | [`outputs_never_replace_the_file_they_read`] |
//! | `--argos-config /dev/zero` or a directory was called a missing configuration | `argos_cli.rs::a_missing_installation_says_what_is_missing` |
//! | `epuck-runtime run --backend null --calibration DIR` ignored the board option | `runtime/tests/robot_binary.rs` (the run options' test) |
//! | a region radius or a warp scale of 1e308 was taken; a cycle of `outside` regions was named twice round | `sim-hal/tests/missions.rs::mission_files_with_mistakes_are_refused_with_their_place`, `sim-hal/tests/missions.rs::beacons_region_chains_and_objective_sections_with_mistakes_are_refused`, `sim-hal/src/model.rs::unknown_and_bad_fields_are_refused_with_their_name` |
//!
//! Found by a fourth probe (issue 13's second session):
//!
//! | defect | test |
//! |---|---|
//! | `irace export` and `--import-real` wrote some files before failing on another | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | a mission file edited between two runs of an experiment: designs scored on two missions, merged | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | a hard link let `--log`, `--steps` or an output write over an input | [`outputs_never_replace_the_file_they_read`], `hal/src/host.rs::the_same_file_under_two_names_is_refused` |
//! | a model named `real`; a tracked run listed twice; a tracked robot 4 m beyond the walls | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | `--method` read over a file's own `# method:`; settings given with `--resume` ignored | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`], `fsm-format/tests/errors.rs::a_method_other_than_the_files_is_refused` |
//! | `--only` of a design locked by a dead host's process exited 0 | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | ARGoS: relative paths run from the scratch directory, a wrapper's child outlived the timeout, absurd or repeated scores taken | `argos_cli.rs::a_relative_configuration_works_from_its_directory_and_a_timeout_stops_the_whole_run`, `evaluate/argos.rs::the_score_and_the_case_are_read_from_the_output` |
//! | control characters in mission names reached the terminal; a region 100 m away was accepted | `sim-hal/tests/missions.rs::mission_files_with_mistakes_are_refused_with_their_place`, `sim-hal/tests/missions.rs::beacons_region_chains_and_objective_sections_with_mistakes_are_refused` |
//! | a robot that said Hello and left kept its place in `sim-serve`; a failed run printed a score on stdout | [`a_robot_that_leaves_before_the_run_frees_its_place`], `lockstep.rs::dead_and_garbled_robots_are_reported_and_the_run_still_ends` |
//! | a step log that could not be written (`--steps /dev/full`) ended the run with success | `runtime/tests/robot_binary.rs::steps_are_logged_for_the_bench` |
//! | names went raw into report.md (a heading, a tag, a link) | `experiment/report/render.rs::names_reach_markdown_as_text_and_html_unchanged` |
//! | `evaluate --trace-run` without a trace, `experiment --robot-schedule --only` ignored an option | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | `report` wrote some files before failing on another; paper scores with a model the plan lacks were taken; a frame with bytes after its message was read | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`], `experiment/paper.rs` (the scores file's test), `hal/src/lockstep.rs::frames_round_trip_and_oversized_ones_are_refused` |
//! | a checkpoint of another design was named by a Rust debug dump; ssh's CR shown as `\r`; port 0 taken | `optimise/design.rs` (the journal's test), `fleet/swarm.rs`, `fleet/robots.rs::mistakes_are_named` |
//!
//! Left from the fourth probe, fixed in a later session:
//!
//! | defect | test |
//! |---|---|
//! | a plan naming one mission (or model) twice, by its built-in name and by a copy of its file or by two paths, counted it twice | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | a `designs` that is a file was reported as an experiment with no finished designs yet | [`reports_refuse_a_result_held_twice_and_say_which_controller_is_missing`] |
//!
//! The fifth probe (2026-12-23):
//!
//! | defect | test |
//! |---|---|
//! | a robot's `verify` output with a multi-byte character at byte 8 panicked `flash --rollback` (after the swap, reported as failed) and `swarm status` | `fleet/swarm.rs::a_checksum_is_read_only_where_the_robot_printed_eight_hex_digits` |
//! | a status file with two `message` lines added a row to `swarm stop`'s table; an unreadable one spanned several rows of `swarm status` | `fleet/swarm.rs::a_stopped_robot_is_one_row_whatever_its_status_file_says` |
//! | `--robot 10.0.1.7 --robot 10.0.2.7` made two robots with id 7 (one seed stream) | `fleet/robots.rs::defaults_apply_and_robots_override_them` |
//! | an ARGoS3 configuration's `timeout_s = 1e300` panicked; `1e-300` failed every run | `evaluate/argos.rs::a_timeout_beyond_a_week_or_below_a_second_is_refused_when_read` |
//! | `parity --markdown`: a non-UTF-8 argument panicked after all the runs; its own input list written over; the path checked after the runs, missing directories created; names and the command line in Markdown raw | `argos_cli.rs::a_parity_report_is_checked_before_its_runs_and_quotes_names_as_text` |
//! | a checkpoint's budget of 10¹⁸ (valid CRC) aborted on a failed allocation; NaN scores, one run with two scores taken | `optimise/design.rs::a_version_1_checkpoint_resumes_without_a_wall_time` |
//! | `--import-real` took the first run of a manifest without a header for the header; an empty one imported nothing and succeeded | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | `bench --distributions` exited 0 when distributions differed and took any number of the older binary's scores; `bench --compare` tabulated NaN or negative times; a bare file name was looked up on `PATH` | `evaluate/bench.rs::an_older_binary_that_gives_no_time_or_not_one_score_per_run_is_refused` (the bare name: `older`, checked by hand) |
//! | `--budget 99999999999999999999` was "not a whole number"; `--threads 100000` did not say 0 is allowed | `cli/values.rs::absurd_numbers_are_refused_when_read` |
//! | `bench --threads 0` was a late error, not a usage error; `--threads 1,1` measured twice | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//!
//! The sixth probe (2026-12-23, issue 13's fourth session):
//!
//! | defect | test |
//! |---|---|
//! | a wheel or range warp's scale of 1e-300 sent every pose to NaN: every run scored 0, exit 0 | `sim-hal/src/model.rs::unknown_and_bad_fields_are_refused_with_their_name` |
//! | control characters of an input file (a TOML snippet, a CSV header) reached the terminal in `gianduja`'s errors; model and plan names took them | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`], `sim-hal/src/model.rs` (the same test as above) |
//! | "copy and run this" hints (`replay --frames`, `experiment`, `design --resume`) printed paths unquoted | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`] |
//! | Graphviz's `dot` was waited for without a limit; one that failed was called not installed | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`] (the time limit: checked by hand, 30 s) |
//! | calibration values no board reports (`k = 1e308`, raw values beyond 0..4095) were taken | `hal/src/epuck/calibration.rs::files_load_with_defaults_for_missing_ones_and_errors_name_the_file` |
//! | `epuck-runtime run --timeout` was taken with `--backend null` or `epuck`, and by `selftest`; a calibration "directory" that is a file ran the robot uncalibrated | `runtime/tests/robot_binary.rs::bad_runs_are_refused_before_touching_the_robot` |
//! | a beacon's `start_step` of the wrong shape was "data did not match any variant of untagged enum StepFile"; a message listed twice was taken | `sim-hal/tests/missions.rs::beacons_region_chains_and_objective_sections_with_mistakes_are_refused` |
//! | a probability of `-0` was written back as `-0` | `fsm-format/tests/errors.rs::a_negative_zero_is_read_as_zero` |
//! | `irace export --budget 1` was taken; an emptied `inputs.toml` let edited missions pass; a result's controller path led `report` out of the experiment | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`], [`failed_commands_change_nothing_and_inputs_stay_what_they_were`], [`reports_refuse_results_the_plan_would_not_have_written`] |
//!
//! The seventh probe (the same session, swarms, experiments, benchmarks, the robot's commands):
//!
//! | defect | test |
//! |---|---|
//! | SIGTERM (Slurm's preemption, time limit, `scancel`) and SIGHUP killed a design or an experiment without its checkpoint, leaving its lock (a SIGHUP ignored under `nohup` stays ignored) | `design_cli.rs::a_terminating_signal_saves_the_checkpoint_as_ctrl_c_does` |
//! | `epuck-runtime selftest` and `stop-wheels` ignored options and arguments they do not take (`selftest --backend null` opened the board) | `runtime/tests/robot_binary.rs::bad_runs_are_refused_before_touching_the_robot` |
//! | `flash --runtime` installed any program (`/bin/ls`) or ran a text file as a script on the robot | `swarm_cli.rs::flash_start_status_stop_and_roll_back_three_robots` |
//! | a robot printing without end filled this machine's memory and one row of the table | `fleet/swarm.rs::a_remote_step_keeps_the_start_of_its_output_and_the_end_of_its_errors`, `fleet/swarm.rs::tables_align_and_mark_failures` |
//! | `bench --compare` and `--distributions` waited for ever on an older binary that hangs; a failure without a message said "failed: " | `process.rs::a_program_is_heard_out_or_stopped_at_the_limit` (the bench's limit of a minute and two seconds per run: checked by hand) |
//! | a lock of a process killed but not yet reaped, or of a later process given the same number, held its design | `lock.rs::a_design_is_run_by_one_process_at_a_time_and_a_dead_ones_claim_is_taken_over` (the reused number; the zombie's state is read, untested) |
//! | `experiment --slurm` ignored `--only` and `--mpi` | [`options_a_command_would_ignore_are_refused`] |
//! | `score-tracking` said a step "does not list every robot" without which (robots numbered from 1); `--import-real` did not name the manifest's line of an unreadable tracking file; the report's plan line counted the real runs as the plan's evaluations; a tick beyond any step was "no tick"; `replay --frames` removed old frames without a word | `experiment/tracking.rs::malformed_files_say_where`, `view/replay.rs::bad_traces_are_refused_naming_the_line` (the line, the plan line and the warning: checked by hand) |
//!
//! Left from the seventh probe, fixed in a later session:
//!
//! | defect | test |
//! |---|---|
//! | `irace export --parallel 100000` and `experiment --slurm --cpus-per-task 100000` were taken | `cli/values.rs::absurd_numbers_are_refused_when_read` |
//! | `--robot-schedule` listed controllers not designed yet without a word; its paths went raw into the CSV | `experiment/mod.rs::a_robot_schedule_counts_what_is_not_designed_and_quotes_its_paths` |
//! | a design directory renamed by hand: `report` found its result and missed its controller | [`reports_refuse_a_result_held_twice_and_say_which_controller_is_missing`] |
//!
//! The eighth probe (2026-12-24: controller files, reports, tracking files, resuming):
//!
//! | defect | test |
//! |---|---|
//! | two `design` runs of one output ran at once, over each other's checkpoint and log | [`the_eighth_probe_stdout_logs_locks_and_marks`], `lock.rs::a_design_is_run_by_one_process_at_a_time_and_a_dead_ones_claim_is_taken_over` |
//! | a standard output that cannot be written (`> /dev/full`) panicked; `--help` then exited 0 | [`the_eighth_probe_stdout_logs_locks_and_marks`] |
//! | `report`: a figure that could not be written was "Is a directory" after other files were written, leaving a temporary file; an earlier report's figures stayed; a controller of another method swapped in was shown as the design's | [`reports_refuse_a_result_held_twice_and_say_which_controller_is_missing`] |
//! | a tracking file naming robot 255 on every step took 400 times its size in memory before its error | `experiment/tracking.rs::malformed_files_say_where` |
//! | `design --log /dev/full` lost the log without a word | [`the_eighth_probe_stdout_logs_locks_and_marks`] |
//! | a copied checkpoint, resumed, wrote over the finished design's controller; a moved one could not be resumed (`-o` refused with `--resume`) | `design_cli.rs::a_design_does_not_resume_on_a_mission_file_edited_since_its_checkpoint` |
//! | a byte-order mark before an `.automode` file hid its `# method:` line | `fsm-format/tests/errors.rs::an_automode_file_may_begin_with_a_byte_order_mark`, [`the_eighth_probe_stdout_logs_locks_and_marks`] |
//! | a start area the robots fill on most seeds only failed late, naming no run | [`the_eighth_probe_stdout_logs_locks_and_marks`] |
//!
//! Left from the eighth probe, fixed in a later session:
//!
//! | defect | test |
//! |---|---|
//! | `evaluate --trace` of a 100,000 s mission built gigabytes of trace in memory | [`the_eighth_probes_leftovers`] |
//! | a field no design writes in `result.json` was ignored | [`reports_refuse_results_the_plan_would_not_have_written`] |
//! | `--rwm0 -0.5` was named `-0` | `fsm-format/tests/errors.rs::integer_parameters_are_truncated_as_the_reference_casts_them` |
//! | processes that found one dead process's lock at once could all take it over | `lock.rs::of_the_takers_of_a_dead_claim_at_once_one_takes_it` |
//!
//! The ninth probe (2026-12-24, a later session: plans, reports, parity, the lockstep link):
//!
//! | defect | test |
//! |---|---|
//! | `inputs.toml` removed after designs began let an edited mission through | [`the_ninth_probe_plans_reports_and_links`] |
//! | `report` on a full disk replaced some files and kept others | `files.rs::atomic_write_replaces_and_leaves_no_temporary` |
//! | `parity` took `[stop@reference ...]` groups, then failed after the earlier groups' ARGoS runs | `evaluate/parity.rs::groups_are_read_with_their_missions_and_limited` |
//! | a plan's mission beside it, run from elsewhere, was "no such file"; Slurm tasks read missions from wherever they ran | [`the_ninth_probe_plans_reports_and_links`] |
//! | `irace export` took a method for a mission its robots cannot hear | [`the_ninth_probe_plans_reports_and_links`] |
//! | a design's directory renamed by hand was run again in full, then refused | [`the_ninth_probe_plans_reports_and_links`] |
//! | a long mission file name: "File name too long" naming nothing; outputs of 240-255 bytes could not be written | [`the_ninth_probe_plans_reports_and_links`], `files.rs::atomic_write_replaces_and_leaves_no_temporary` |
//! | with `--log-format json`, the error that ended the run was plain text | [`the_ninth_probe_plans_reports_and_links`] |
//! | a tracked run listed twice through a hard link (or a copy) was imported twice | [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | a stop threshold of 1e300, a disc of 1e-300 m, a light 100 km away or of intensity 1e308 were taken | `sim-hal/tests/missions.rs::mission_files_with_mistakes_are_refused_with_their_place` |
//! | `epuck-runtime` printed a simulator's NaN score as the run's, and its refusal's line breaks raw | [`a_lying_simulator_is_not_believed`] |
//! | `bench` timed a mission named twice, took `--rounds` without `--compare`, said a cause twice; `epuck-runtime --duration 0.15` ran 1 step; a heading of 1e300 rad was taken | [`the_ninth_probe_plans_reports_and_links`], `runtime/tests/robot_binary.rs` (the run options' test), `experiment/tracking.rs::malformed_files_say_where` |
//!
//! The tenth probe (2026-12-24, the same session: every method, interruptions, links, names):
//!
//! | defect | test |
//! |---|---|
//! | an output that was a symbolic link was replaced by a file (as root, `--svg /dev/stdout` replaced `/dev/stdout`); a trace to standard output came out of order | [`the_tenth_probe_links_fifos_and_names`] |
//! | `design --log FIFO` (or `-o FIFO`) waited for a reader, deaf to signals; a device as `--checkpoint` was "already there, remove it"; a file name not in UTF-8 failed after the first checkpoint | [`the_tenth_probe_links_fifos_and_names`] |
//! | `evaluate --engine argos` ran the built-in STOP for an edited copy that kept its name | [`the_tenth_probe_links_fifos_and_names`] |
//! | control characters in a controller's file name reached the terminal from `evaluate`, `verify`, `inspect` | [`the_tenth_probe_links_fifos_and_names`] |
//! | with `--log-format json`, progress lines were plain text | [`the_tenth_probe_links_fifos_and_names`] |
//!
//! The eleventh probe (2026-12-24, fourth session: controller imports, the fleet commands, the
//! robot binary's options, irace):
//!
//! | defect | test |
//! |---|---|
//! | irace's target runner took a warning line for the CSV: every cost 0 | [`the_eleventh_probe_imports_and_irace`] |
//! | calibration files read whole (/dev/zero filled the robot's memory) or opened blocking (a FIFO held it) | `hal/src/epuck/calibration.rs::calibration_files_are_regular_and_small` |
//! | SIGTERM ignored while waking a silent base (12 s at `--serial-wait 1`) | `runtime/tests/robot_binary.rs::a_signal_while_waking_a_silent_base_ends_the_wait` |
//! | `flash`/`swarm` took a robot whose ssh ran nothing and exited 0 as done | [`the_eleventh_probe_robots_that_answer_nothing_forge_rows_or_hang`] |
//! | a status file's `pfsm_state` added rows to `swarm status`; direction overrides in hosts | [`the_eleventh_probe_robots_that_answer_nothing_forge_rows_or_hang`] |
//! | `controller import` ignored the file's `# method:` line | [`the_eleventh_probe_imports_and_irace`] |
//! | `--strict` ignored with `--irace-line`; its error columns counted from after the id | `optimise/interop.rs::irace_lines_become_controllers` |
//! | `swarm start` called a run that finished at once FAILED; a rollback without the runtime blamed the controller | [`the_eleventh_probe_robots_left_in_odd_states`] |
//! | (the review of those fixes) the end marker's `&&` turned the steps' `set -e` off | [`the_eleventh_probe_robots_left_in_odd_states`] |
//! | `epuck-runtime`'s usage errors echoed arguments raw | [`the_tenth_probes_leftovers_fifos_frames_and_argos`] (its errors, escaped where printed) |
//! | SIGTERM to `flash`/`swarm` left their ssh processes running | [`the_eleventh_probe_robots_that_answer_nothing_forge_rows_or_hang`] |
//!
//! Left from the tenth probe, fixed in the next session:
//!
//! | defect | test |
//! |---|---|
//! | a FIFO no process reads held `show --svg` and `evaluate --trace` until a signal | [`the_tenth_probes_leftovers_fifos_frames_and_argos`] |
//! | `replay --frames` onto a file said "File exists"; a `dot` that printed nothing left an empty SVG | [`the_tenth_probes_leftovers_fifos_frames_and_argos`] |
//! | `--engine argos` refused a copy of a built-in mission that differed in a comment, created a missing `TMPDIR`, read an empty `GIANDUJA_ARGOS` as a file named "" | [`the_tenth_probes_leftovers_fifos_frames_and_argos`] |
//! | direction overrides in file names reached the terminal from `epuck-runtime`, and its errors' paths raw; a FIFO as its `--steps` held it, deaf to SIGTERM | [`the_tenth_probes_leftovers_fifos_frames_and_argos`], `hal/src/host.rs::what_acts_on_a_terminal_is_shown_not_sent` |
//! | two links to one output took two locks; a dangling `--checkpoint` link to the coming controller was not caught | [`the_tenth_probes_leftovers_fifos_frames_and_argos`] |
//! | `sim-serve`'s surviving robots printed a score with success when others had failed | `lockstep.rs::dead_and_garbled_robots_are_reported_and_the_run_still_ends` |
//! | Ctrl-C on an EvoCom design waited for the whole generation; a crash lost it | `optimise/design.rs::an_interrupt_ends_a_large_batch_after_a_part_and_keeps_that_part` |
//! | `replay` took a trace whose steps or header disagreed with its own mission (swarm size, length, beacon) | `view/replay.rs::a_trace_must_agree_with_its_own_mission` |
//!
//! The twelfth probe (2026-12-24, fifth session: fuzzed controller files, strings and missions,
//! kills at random moments, full disks, lying simulators):
//!
//! | defect | test |
//! |---|---|
//! | a new design onto a finished one's controller emptied its log at once (and replaced the controller at its end) | `design_cli.rs::one_and_two_threads_and_an_interrupted_design_give_the_same_controller` |
//! | Ctrl-C or SIGTERM during `report` (and the other commands without a checkpoint) left its atomic writes' temporary files for good (and `--engine argos` its scratch directory: `files.rs::the_temporaries_a_signal_would_remove_are_exactly_those_still_beside_their_files`) | [`the_twelfth_probe_an_interrupted_report_leaves_no_temporary_file`] |
//! | a mission's `[reference_objective]` and `[argos_objective]` were checked only when selected | `sim-hal/tests/missions.rs::beacons_region_chains_and_objective_sections_with_mistakes_are_refused` |
//! | `epuck-runtime` left its status file's temporary when the rename failed | `runtime/src/bin/epuck-runtime/status.rs::status_files_are_toml_with_quoted_strings` |
//! | the robot's lockstep client believed a run shorter or longer than its `Welcome`, of 0 steps, or of NaN readings | `hal/src/lockstep.rs::a_server_that_contradicts_its_welcome_is_not_believed` |
//! | `paper/MISSION-METHOD.json` took fields no version writes | `experiment/paper.rs::paper_scores_are_kept_and_checked_against_the_plan` |
//!
//! The thirteenth probe (2026-12-24, fifth session: experiment directories, imports, standard
//! streams, environment):
//!
//! | defect | test |
//! |---|---|
//! | `--import-real` checked neither the plan nor the mission files (real runs scored on an edited mission) | `experiment_cli.rs::a_killed_experiment_resumes_to_the_same_results_and_reports` (another plan), `experiment/mod.rs::an_import_checks_the_experiment_and_writes_nothing_else` (an edited mission) |
//! | one tracked run could count for two designs across two imports; real scores a mix of two manifests | `experiment_cli.rs` (`import_simulated_real_runs`) |
//! | both binaries panicked when standard error could not be written (a full disk under a robot's log) | [`the_thirteenth_probe_named_fifos_as_inputs_and_a_full_stderr`] |
//! | a controller of the same method swapped into an experiment was shown as the design's | `experiment_cli.rs::a_killed_experiment_resumes_to_the_same_results_and_reports` |
//! | a named FIFO as an input (a result, a plan, a controller, a manifest) waited for a writer | [`the_thirteenth_probe_named_fifos_as_inputs_and_a_full_stderr`] |
//! | Graphviz's output was read whole, however large | `process.rs::a_program_is_heard_out_or_stopped_at_the_limit` |
//!
//! Left from the twelfth and thirteenth probes, fixed in the next session (2026-12-24, sixth):
//!
//! | defect | test |
//! |---|---|
//! | `evaluate --trace -`, `replay -o -` (and the robot's `--status -`) made a file named `-` | [`an_output_named_dash_is_refused_not_made`] |
//! | `runs.csv` and tracking files took no quoted fields (a spreadsheet's `"17","run 17.csv"`) | `text.rs::csv_fields_take_quotes_as_spreadsheets_write_them`, `experiment_cli.rs` (`import_simulated_real_runs`) |
//!
//! The fourteenth probe (2026-12-24, sixth session: kills at random moments and at exact system
//! calls, full disks, two commands at once):
//!
//! | defect | test |
//! |---|---|
//! | `design --log` onto a controller, or onto another design's checkpoint, replaced it (and two designs shared one log) | [`the_fourteenth_probe_logs_onto_controllers_shared_status_files_and_writes_under_a_design`] |
//! | two `epuck-runtime run` on one `--status` or `--steps` took turns in it; `swarm stop` stopped one of them | [`the_fourteenth_probe_logs_onto_controllers_shared_status_files_and_writes_under_a_design`] |
//! | two experiments of two plans, started at once on a new directory, both ran (and mixed it) | `files.rs::a_new_file_is_made_once_of_two_tries` |
//! | `replay --frames` on a full disk left a cut PNG, and showed a debug dump | manual (a tmpfs full: whole frames and `cannot write FRAME`); frames are drawn in memory and written atomically |
//! | `controller convert`/`import` onto a design's output while it ran was replaced at its end | [`the_fourteenth_probe_logs_onto_controllers_shared_status_files_and_writes_under_a_design`] |
//! | temporaries and lock claims left by SIGKILL stayed for good | [`the_fourteenth_probe_logs_onto_controllers_shared_status_files_and_writes_under_a_design`] |
//! | a design whose log was cut by a full disk ended with no word of it; step-log errors named no file; `--checkpoint` onto a controller said to resume it; `--resume` of a finished design said only "No such file"; "1 designs merged" | manual (a full tmpfs, then space freed: `Outcome::log_cut`), `robot_binary.rs::steps_are_logged_for_the_bench`, the same test |
//!
//! Left from the fourteenth probe, and the fifteenth probe (2026-12-24, seventh session:
//! resource use, hangs, sim-serve against hostile clients):
//!
//! | defect | test |
//! |---|---|
//! | a design log cut inside its first record was "not a design's log" on a resume | `cli/design.rs::a_design_s_first_record_cut_short_is_still_its_log` |
//! | `irace export`, `--slurm` and `--paper` on a full disk left some files, or empty directories | `files.rs::a_failed_write_into_a_new_directory_leaves_no_directory`; manual for `irace export` (a full tmpfs) |
//! | a few silent TCP connections stalled `sim-serve`'s join and its run | `lockstep.rs::connections_that_never_say_hello_hold_up_no_robot` |
//! | a robot sending commands ahead of its readings ran to a valid score | `lockstep.rs::a_robot_that_sends_commands_ahead_of_its_readings_is_failed` |
//! | a mission with a 20,000-region `outside` chain (or 20,000 floor entries) took minutes to load | `sim-hal/tests/missions.rs` (the limits on regions, floor lists and chains) |
//! | `evaluate --format json` of 10⁷ runs took 12.9 GB | manual (`/usr/bin/time`: 1.3 GB → 53 MB for 10⁶ runs, the same bytes) |
//! | `replay` held traces longer than `evaluate --trace` may write | `view/replay.rs::bad_traces_are_refused_naming_the_line` |
//! | a TOML error quoted a 600,000-character line; 90,000 unknown AutoMoDe keys gave 90,000 warnings | `hal/src/host.rs::long_lines_of_a_message_are_cut`, `fsm-format/tests/errors.rs::a_flood_of_unknown_tokens_is_told_in_a_few_lines` |
//! | a paper scores file was read without a size cap; absurd `seconds` printed as 301 digits | none of its own: the cap is `files::read_text`'s, as for result files; `hal::limits::Shown` |
//!
//! The sixteenth probe (2026-12-24, eighth session: outputs, statistics, benchmarks):
//!
//! | defect | test |
//! |---|---|
//! | the rank-sum test called samples that tie throughout significant (p = 0), and moved a statistic at its mean (R's `sign(0)` is 0): `report`, `parity`, `bench --distributions` | `experiment/stats.rs::rank_sum_matches_r_with_and_without_ties`, [`the_sixteenth_probe_outputs_replaced_benches_and_seeds`] |
//! | `controller import` and `convert` replaced any file their output named (a plan, a mission, a design) | [`the_sixteenth_probe_outputs_replaced_benches_and_seeds`] |
//! | ssh's CR shown as `\r` in the fleet's tables again (escaped before the line was trimmed) | `fleet/swarm.rs::a_failure_is_its_last_line_without_ssh_line_ends` |
//! | `bench --compare` of a mission file blamed the older binary; `--rounds` with `--distributions` and `--threads` with `--compare` were ignored | `evaluate/bench.rs::bench_lines_are_read_back_with_their_missions_and_times`, [`the_sixteenth_probe_outputs_replaced_benches_and_seeds`] |
//! | a beacon of range 0 (never heard) or 1e308 was taken | `sim-hal/tests/missions.rs::beacons_region_chains_and_objective_sections_with_mistakes_are_refused` |
//! | `irace export --seed` was taken modulo 2³¹ − 1 (two seeds, one scenario) | [`the_sixteenth_probe_outputs_replaced_benches_and_seeds`] |
//! | a missing controller was "an unknown controller file extension" | [`the_sixteenth_probe_outputs_replaced_benches_and_seeds`] |
//! | `epuck-runtime --backend sim=127.0.0.1:99999` was tried, and failed with exit 1 | `runtime/tests/robot_binary.rs::a_simulator_address_that_cannot_be_is_bad_usage` |
//!
//! The seventeenth probe (the same session: replays, experiments, sim-serve, resuming):
//!
//! | defect | test |
//! |---|---|
//! | `evaluate --trace` (and `--replay`, `replay -o`, the robot's `--steps` and `--status`) replaced any file it named: a controller, a plan | [`the_seventeenth_probe_outputs_of_other_kinds_and_edited_traces`] |
//! | a right-to-left override in a controller's file name reordered the replay page's title | [`the_seventeenth_probe_outputs_of_other_kinds_and_edited_traces`] |
//! | `replay` took ticks beyond the mission, a score of `"lots"`, a behaviour of `"<script>"` | [`the_seventeenth_probe_outputs_of_other_kinds_and_edited_traces`] |
//! | `sim-serve` dropped a late robot, or all when the swarm never filled, without telling them why | `lockstep.rs::a_robot_of_another_protocol_is_refused_and_a_missing_swarm_times_out` (a late robot's message: checked by hand, SIGSTOP for 3 s under `--step-timeout 1`: "lockstep server refused the robot: robot 18 failed at step 924: ...") |
//! | an edited result's index said "move it back" to a directory no design has; a record of a file the plan does not read called it "not there" | [`the_seventeenth_probe_outputs_of_other_kinds_and_edited_traces`], [`failed_commands_change_nothing_and_inputs_stay_what_they_were`] |
//! | "1 ticks", "1 runs" | none: `text::counted` |
//!
//! Left from the seventeenth probe, fixed in the next session (2026-12-24, ninth):
//!
//! | defect | test |
//! |---|---|
//! | `controller show --svg` replaced any SVG (a report's figure) | [`outputs_never_replace_the_file_they_read`] |
//! | `replay` held about 240 MB per million robot-steps | manual (`/usr/bin/time -v`: 273 MB → 129 MB for 10⁶ robot-steps, the same page, `cmp`) |
//!
//! The eighteenth probe (the same session: outputs of other kinds, long runs, messages):
//!
//! | defect | test |
//! |---|---|
//! | `parity --markdown` replaced any file (a plan, notes, a plan behind a link) | `argos_cli.rs::a_parity_report_is_checked_before_its_runs_and_quotes_names_as_text` |
//! | `irace export` replaced a scenario tuned by hand, and a plan behind one of its names | [`irace_scenarios_and_slurm_scripts_edited_by_hand_are_kept`] |
//! | `experiment --slurm` replaced scripts edited for a site without a word | [`irace_scenarios_and_slurm_scripts_edited_by_hand_are_kept`] |
//! | an interrupted `parity` lost every ARGoS3 run | `argos_cli.rs::an_interrupted_parity_resumes_from_the_argos_runs_it_kept` |
//! | `replay --frames` removed files named like frames that were not, and wrote frames before failing on a name | [`replay_frames_replace_and_remove_only_frames`] |
//! | an EvoCom design stopped inside a generation said "after 0 simulations" | manual (SIGTERM after 6 s: "after 768 of 2200 simulations") |
//! | "1 designs", "1 tasks", "1 runs", "1 steps", "all 1 robots", "1 thread(s)" | [`irace_scenarios_and_slurm_scripts_edited_by_hand_are_kept`] (the Slurm line); `text::counted` elsewhere |
//! | `design --resume` of a checkpoint whose mission file moved called the mission unknown, not the checkpoint's | [`a_resumed_design_says_its_checkpoint_names_a_mission_file_gone`] |
//! | `bench` named a mission file's rows by the built-in it copies, and the file nowhere | [`bench_names_mission_files_and_usage_errors_speak_json`] |
//! | usage errors under `--log-format json` were plain text (both binaries) | [`bench_names_mission_files_and_usage_errors_speak_json`] |
//! | `sim-serve` logged a debug dump for a command before Hello, and told the robot nothing | `lockstep.rs::a_robot_of_another_protocol_is_refused_and_a_missing_swarm_times_out` |
//! | `report` wrote through a link at `DIR/report.md` onto its target (a plan) | [`reports_refuse_a_result_held_twice_and_say_which_controller_is_missing`] |
//! | a robot `-1` or a step of 20 digits was "not an integer" in a tracking file; a design `-1` in runs.csv "not a number: invalid digit" | `experiment/tracking.rs` (the bad files' test) |
//!
//! The nineteenth probe (the same session: controller formats fuzzed — 12,500 flipped files,
//! every truncation —, the e-puck back end against a pty, lockstep clients, fleets; no crash):
//!
//! | defect | test |
//! |---|---|
//! | `evaluate` reported a mission or model file by its `name`, a built-in's for an edited copy | [`the_nineteenth_probe_files_are_named_as_files`] |
//! | a mission or model named `""` was taken | [`the_nineteenth_probe_files_are_named_as_files`], `sim-hal/src/model.rs` tests |
//! | a mission file named `x@reference` was "no such file" | [`the_nineteenth_probe_files_are_named_as_files`] |
//! | "1 robot(s)", "1 bytes", "1 thread(s)"; "its score" of a run | `lockstep.rs`, `fsm-format/tests/errors.rs::binary_refusals_say_why` |
//! | sim-serve: a debug dump for a second Hello, the decoder's words for a bad frame, a bad Hello closed without a word | `lockstep.rs::a_robot_of_another_protocol_is_refused_and_a_missing_swarm_times_out` |
//! | a seed past 64 bits was "too large to fit in target type" | [`item_12_absurd_numbers_are_refused_at_parse_time`] |
//! | `epuck-runtime --version run FILE --backend epuck` exited 0, the run not done | `robot_binary.rs` (the options' test) |
//! | `--status ''`, `--steps ''` failed when opened, with a blank name | `robot_binary.rs` (the options' test) |
//! | `evaluate --trace /dev/full` said "cannot write" twice | [`the_nineteenth_probe_files_are_named_as_files`] |
//!
//! The twenty-first probe (2026-12-25, eleventh session of issue 13):
//!
//! | defect | test |
//! |---|---|
//! | `experiment` ran its evaluation to the end after Ctrl-C, and exited 0 | `experiment_cli.rs::ctrl_c_while_a_design_is_evaluated_stops_the_experiment_and_keeps_its_checkpoint` |
//! | budgets of 10⁸ and 10⁹ sat for minutes in the race's bookkeeping, deaf to Ctrl-C | `irace_synthetic.rs::a_seeded_race_gives_the_same_elites_as_before_its_bookkeeping_changed`, `optimise/irace` (`a_race_order_holds_every_planned_row_once_and_leaves_out_the_rows_not_run`); manual: 10⁶ on a 2-robot mission, bookkeeping 60.7 s → 4.1 s, the same controller |
//! | a plan `...toml` put its experiment in `experiments/..` | `experiment_cli.rs::a_plan_whose_name_gives_no_directory_of_its_own_is_refused` |
//! | `epuck-runtime --steps --duration 1` took `--duration` for the log's name | `robot_binary.rs` (the options' test) |
//! | `swarm start` stopped a runtime still waking its base after 3 s | `swarm_cli.rs::a_robot_slow_to_wake_its_base_is_waited_for` |
//! | `replay` said both outputs were required | [`the_twenty_first_probe_usage_and_device_mistakes_are_said_plainly`] |
//! | "wrote" lines printed a path's escapes and line breaks raw | [`the_twenty_first_probe_paths_said_on_the_standard_output_are_printable`] |
//! | `p = -0.0` gave another checksum than its AutoMoDe string | `fsm-format/tests/errors.rs::a_negative_zero_is_zero_in_every_form` |
//! | a model file's mistake had no line, a mission file's `[model]` mistake no file; a count "from 0 to 18446744073709551615"; "(its bytes: [])" | [`the_twenty_first_probe_model_mistakes_have_their_line`] |
//! | "Not a typewriter" for a file as --serial; a directory as the older binary "Permission denied" | [`the_twenty_first_probe_usage_and_device_mistakes_are_said_plainly`] |
//! | `--trace /dev/stdout --format json` put the trace before the JSON, which no parser then reads | `evaluate_cli.rs::a_trace_is_not_mixed_into_a_machine_readable_report_on_the_standard_output` |
//!
//! The twenty-second probe (2026-12-25, twelfth session of issue 13):
//!
//! | defect | test |
//! |---|---|
//! | a plan's mission file named with an ESC reached the terminal, the designs' directories, the report and its SVG figures (no longer XML) | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`] |
//! | `epuck-runtime run --steps /dev/stdout` ended the JSON Lines with its closing line | `robot_binary.rs::a_step_log_on_standard_output_keeps_it_to_itself` |
//! | `replay --frames DIR` left another's `frame-0010.png` among the frames, for the video's glob to take | [`replay_frames_replace_and_remove_only_frames`] |
//! | `design --log /proc/version` was taken for an empty file (its size is 0) and written into | [`the_fourteenth_probe_logs_onto_controllers_shared_status_files_and_writes_under_a_design`] |
//! | `evaluate --argos-config FILE` was ignored without `--engine argos`; `-` and `/dev/stdout` as a controller output got two other messages; bench's older binary `/bin/true`, the runtime, a missing file failed late or on the wrong line; a robot id above 255 and `swarm`'s required robots were said wrongly | [`the_twenty_second_probe_ignored_options_standard_output_and_older_binaries`] |
//! | a plan's `designs` was "from 0 to 4294967295" or "from 1 to 100000" by its size | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`] |
//! | debug forms: `real scores [1.0, 2.0]`, "within 500ms", "(Serde Deserialization Error)", "(allowed: [0, 85])"; `epuck-runtime`'s "ERROR" beside "epuck-runtime:"; "2 tasks of 1 cores", "1 group(s)", "(1e300, 2e-1) m"; a newline raw in an unknown mission's name | `fsm-format/tests/errors.rs`, `lockstep.rs`, `experiment/tracking.rs::malformed_files_say_where` (the others by hand) |
//! | a swarm's two spellings of one install_dir (`/x/`, `/x`) were two robots | `fleet/robots.rs::mistakes_are_named` |
//! | ARGoS3's case of another mission was recorded (`black` for STOP) | `evaluate/argos.rs::the_score_and_the_case_are_read_from_the_output` |
//!
//! The twenty-third probe (2026-12-25, twelfth session of issue 13):
//!
//! | defect | test |
//! |---|---|
//! | two missions of one figure stem (`mini2.toml`, a file `mini2-toml-e8dedf7a`) drew one boxplot over the other | [`the_twenty_third_probe_figures_of_one_name_and_figures_not_a_report_s`] |
//! | `report` replaced or removed SVG and PNG files of one's own under its figures' names | [`the_twenty_third_probe_figures_of_one_name_and_figures_not_a_report_s`], [`reports_refuse_a_result_held_twice_and_say_which_controller_is_missing`] |
//! | a `result.json` that is a link to nowhere was left out of the report without a word | [`the_twenty_third_probe_figures_of_one_name_and_figures_not_a_report_s`] |
//! | the exported `target-runner` put an unchecked configuration id in its file names | [`the_twenty_third_probe_figures_of_one_name_and_figures_not_a_report_s`] |
//! | `parity --markdown /dev/stdout` made `/dev/stdout.argos-runs.jsonl`; its runs were kept "as they end" (per controller) and keyed by the thread count | by hand (the message and key changed; see `evaluate/parity.rs`) |
//! | scores of a billion ran into the boxplot's axis title; tiny probabilities filled the graph's labels; `1e400` was "not a number"; `sim-serve --host [::1]` failed | `experiment/plots.rs::large_scores_are_labelled_in_exponent_form`, `fsm-format/src/describe.rs::the_graph_s_labels_show_tiny_numbers_short`, `fsm-format/tests/errors.rs::malformed_numbers_name_the_token_and_column` (the host by hand) |
//!
//! Its leftovers, mended in the thirteenth session:
//!
//! | defect | test |
//! |---|---|
//! | `parity --paper 15` ran the paper's 14 designs per group without a word | [`the_twenty_third_probe_s_leftovers`] |
//! | an `.automode` file of several lines was placed by its column in the lines joined; `--rwm0 0.5` was said to be "0" alone; a `--brd0` outside its state's block was "needed" | `fsm-format/tests/errors.rs::an_automode_file_of_several_lines_is_placed_by_line_and_column`, `integer_parameters_are_truncated_as_the_reference_casts_them`, `a_key_outside_its_block_is_said_to_be`, [`the_twenty_third_probe_s_leftovers`] |
//! | a file that is not a controller "starts with [68, 65, 6c, 6c]" | `fsm-format/tests/errors.rs::binary_refusals_say_why`, [`the_twenty_third_probe_s_leftovers`] |
//! | EvoCom's and random search's first line gave the budget, not the simulations they run, and their progress ended short of 100% | `optimise/design.rs::a_design_in_whole_steps_tells_what_it_will_run_and_runs_it` |
//! | Table 4's "–" stood both for no runs and for a reference median of 0 | `experiment/report/tables.rs::a_relative_median_against_a_reference_of_zero_says_so` |
//!
//! The twenty-fourth probe (2026-12-25, thirteenth session of issue 13: full disks, kills, odd
//! destinations; every resume after SIGKILL, SIGTERM and SIGINT gave the same controller):
//!
//! | defect | test |
//! |---|---|
//! | `replay --frames` that failed midway (a full disk) left this trace's first frames beside an earlier one's last | by hand on a 1 MiB tmpfs (the frames are now written all or none, as `files.rs::atomic_write_replaces_and_leaves_no_temporary` checks) |
//! | a rewritten file lost its mode (0600 became 0644) | `files.rs::a_replaced_file_keeps_its_mode` |
//! | an output under a regular file (`afile/x.toml`) was said to be in a directory that "does not exist" | `files.rs::outputs_may_not_overwrite_inputs_or_each_other` |
//! | no directory was flushed after a rename, nor the design log at the end, before the checkpoint went | by hand (strace) |
//! | `design --force` empties the earlier log as it starts, the controller only at the end | decided and said in `--force`'s help: the log is written as the design goes, and its resume rewrites it |
//! | temporaries of a killed process stay for a minute; a report killed between its renames mixes two | decided (a minute guards against a process on another machine of one name; `files::write_all_atomic` says a rename that fails midway does so) |
//! | `epuck-runtime` leaves its empty `.NAME.lock` files | decided: removing a flock'd file races with the next run's lock (`status.rs::Claim`) |
//!
//! The thirteenth session's review of `experiment/mod.rs` and `sim-hal/src/mission.rs`:
//!
//! | defect | test |
//! |---|---|
//! | a beacon's `switch_step` no scored step sees (from the mission's steps − 2) was taken | `sim-hal/tests/missions.rs::beacons_region_chains_and_objective_sections_with_mistakes_are_refused` |
//! | `target_by_message` gave one byte two regions under two spellings (`"1"`, `"01"`) | the same |
//! | `experiment --robot-schedule` read a result's controller path (`../../x`) unchecked | [`reports_refuse_results_the_plan_would_not_have_written`] |
//! | a design directory that could not be looked at was left out of the results without a word | not tested: these machines run the suite as root, who can look at every directory |
//! | a plan's `budget` was "from 0 to 18446744073709551615", `1e20` a float's type | [`input_text_reaches_the_terminal_printable_and_hints_are_quoted`] |
//!
//! The thirteenth session's review of `fleet/swarm.rs`, `fleet/robots.rs` and `view/replay.rs`:
//!
//! | defect | test |
//! |---|---|
//! | a login script's greeting was read as the step's answer (status unreadable, the pid a date) | `fleet/swarm.rs::a_step_is_done_only_when_its_marker_is_its_last_line` |
//! | `ssh_options` could not override the timeouts (ssh keeps an option's first value) | by hand (the order in `swarm.rs::remote`, said in docs/robot.md) |
//! | a runtime killed while `starting` was not said to be gone; without `setsid` a stopped start left the runtime running | `fleet/swarm.rs::the_shell_and_the_status_row_count_the_same_states_as_a_live_run` (the kill by hand) |
//! | ssh killed by a signal gave an empty row; a robot's clock line of any number overflowed | by hand |
//! | a rollback did not `sync`, as a flash does | by hand |
//! | an `install_dir` with escapes reached the terminal; a bad name was printed raw before it was refused | `fleet/robots.rs::mistakes_are_named` |
//! | a frame's picture under another name (`frame-0001-edited.png`) was neither refused nor removed; all the frames were held in memory | [`replay_frames_replace_and_remove_only_frames`] |
//! | a trace whose starting poses (tick 0) lead its steps was refused when its header counts them | `view/replay.rs::starting_poses_may_lead_the_steps_a_header_counts` |
//!
//! The twenty-fifth probe (2026-12-25, thirteenth session: the robot runtime and the lockstep
//! server; controller files, odd outputs and bad clients were all refused cleanly):
//!
//! | defect | test |
//! |---|---|
//! | a `--backend sim` robot heeded SIGINT only after its whole `--timeout` (a swarm filling, a silent server); its connection waited the kernel's two minutes, its writes for ever | `lockstep.rs::a_signal_while_the_swarm_fills_ends_the_robot_at_once` (connect and write bounds by hand) |
//! | a step log that could not be written left the status file saying `finished` beside an exit of 1 | `runtime/tests/robot_binary.rs::steps_are_logged_for_the_bench` |
//! | `--start-at` 25 years ago ran at once (one a day ahead is refused) | `runtime/tests/robot_binary.rs::a_start_time_a_day_or_more_from_now_is_refused` |
//! | `sim-serve` said a robot stopped by a signal had a "Broken pipe"; a server's 60 kB refusal was printed whole; `rwm = 1e308` was told as 309 digits | by hand; `hal/src/lockstep.rs::a_refusal_is_told_printable_and_short`; `fsm-format/tests/errors.rs::text_refusals_name_the_field` |
//! | "141 when its standard output was closed": `>&-` exits 0 | decided and said in docs/robot.md: Rust's standard output drops what is written to a descriptor never open |
//! | a hard link to a running step log, or a removed `.NAME.lock`, got round the one-run-per-file claim | `runtime/tests/robot_binary.rs::a_running_step_log_is_claimed_under_every_name` (fixed in the fourteenth session for step logs; a status file, replaced at every update, is claimed by its name alone: docs/robot.md) |
//! | a robot's Act before its first Sense, sent while the swarm fills, was taken as the answer to it | `lockstep.rs::a_command_sent_while_the_swarm_fills_fails_its_robot` (fixed in the fourteenth session) |
//!
//! The twenty-sixth probe (2026-12-25, fourteenth session: resuming across the optimisers'
//! revision, interruptions, the irace export under the real irace 3.5):
//!
//! | defect | test |
//! |---|---|
//! | the exported target runner failed `irace --check` (irace names its test configurations `testConfig1`) | `irace_interop.rs::irace_tunes_through_our_target_runner_and_its_best_configuration_imports`, [`the_twenty_third_probe_figures_of_one_name_and_figures_not_a_report_s`] |
//! | a copied checkpoint, resumed without `-o` before the original finished, wrote beside the original | `design_cli.rs::a_design_does_not_resume_on_a_mission_file_edited_since_its_checkpoint` |
//! | an experiment's checkpoint held its controller's, log's and checkpoint's paths relative to where the experiment ran: `design --resume` of it from elsewhere wrote there | by hand (`experiment/mod.rs::run_design` makes them absolute; a mission file stays as the plan names it) |
//! | an earlier build's race checkpoint: the resume said to start anew, the new design said to resume; an experiment stopped at it | `experiment_cli.rs::a_design_an_earlier_build_began_is_left_and_the_others_go_on` |
//! | the design's "core-s" were the threads' wall time | by hand: said as the threads' time, beside the process's CPU |
//! | `continue with: gianduja design --resume -x.gfsm.checkpoint` could not be pasted | `text.rs::path_word` (by hand) |
//! | `irace export` into a directory with a newline offered a command naming another; its hint named an `irace` not on PATH | by hand |
//! | `bench --mission A --mission B` times EvoCom on A only, unsaid | said in `--help` |
//! | a resumed design's "not run" counts repeats spared before the interruption as read from the checkpoint | decided: both are runs not simulated by this process, each counted once |
//!
//! The fourteenth session's reviews: of the irace changes against irace 3.5 (no defect), of
//! EvoCom against the code of the paper's results (KenN7/ARGoS3-NEAT: the mutation's gene order,
//! D8, and the floor inputs, E2, fixed; the rest recorded in docs/semantics.md), and of the
//! statistics against R:
//!
//! | defect | test |
//! |---|---|
//! | a rank-sum p-value far in the tail was 0 in one order of the pair | `experiment/stats.rs::rank_sum_matches_r_with_and_without_ties` |
//! | a quartile between two infinities was NaN | `experiment/stats.rs::quartiles_follow_r_type_7` |
//! | a significant pair of one median named each row the better in its own cell | `experiment/report/tables.rs::a_pair_of_one_median_is_told_apart_by_its_means_in_both_cells` |
//! | an EvoCom network's ground inputs were each sensor's reading thresholded, not the reference model's floor | `runtime/tests/executor.rs::evocom_ground_inputs_are_the_reference_model_s_floor` |
//! | EvoStick's mild last fifth of the genes was the last output's row | `optimise/evolution.rs::the_mild_last_fifth_is_the_last_inputs_weights_to_every_output` |
//! | an individual whose score is NaN would rank first | `optimise/evolution.rs::a_score_that_is_no_number_ranks_last` |
//!
//! The twenty-seventh probe (2026-12-25, fifteenth session: combinations of commands, less
//! travelled options, hints to paste):
//!
//! | defect | test |
//! |---|---|
//! | a controller put at a design's `-o` after an interruption (or while it ran) was replaced by the resumed design without a word | `design_cli.rs::one_and_two_threads_and_an_interrupted_design_give_the_same_controller`, `optimise/design.rs::a_file_put_at_the_output_while_the_design_runs_is_not_replaced` |
//! | `experiment --paper`'s `gianduja report DIR` hint was the directory unquoted (`q$(id)` ran `id`); the experiment's own hint could not be pasted for a directory starting with a dash | by hand (`text::path_word`) |
//! | `replay --frames`'s ffmpeg glob took the directory's `*` and `[` as patterns, and other directories' frames | `cli/replay.rs::the_frames_glob_matches_only_its_directory` |
//! | `evaluate` and `flash` said to give `--method`, which they do not take | [`the_twenty_seventh_probe_messages_name_what_the_command_takes`] |
//! | `--import-real` asked for `--case` and `--beacon-start`, options of `score-tracking` | `experiment/tracking.rs::what_a_run_does_not_say_is_asked_for_where_it_is_given` |
//! | a model file was named by its `name` in a mission's `[model]` error | [`the_twenty_seventh_probe_messages_name_what_the_command_takes`] |
//! | random search's too-small budget listed the other searches' minimums | [`the_twenty_seventh_probe_messages_name_what_the_command_takes`] |
//! | `experiment --paper`, interrupted, ended without a word | by hand: it says what it kept |
//! | a one-method report's Table 4 was a column of missions | by hand: said in a sentence |
//! | `epuck-runtime run --steps /dev/stdout \| head` exits 1, not 141 | decided: the step log is a file the user names, and one that cannot be written stops the robot with its reason |
//!
//! The fifteenth session's review of its own change:
//!
//! | defect | test |
//! |---|---|
//! | networks the builds from a1e2b42 to 075f1e1 designed with the filtered floor are version-1 files, read as each sensor's level | `experiment/mod.rs::a_network_the_window_s_builds_designed_is_read_as_designed_and_may_be_marked`, `controller_cli.rs::a_network_s_floor_inputs_are_marked_by_convert` |
//! | a network flashed onto a robot whose runtime is of an earlier build was said to have arrived corrupted | `swarm_cli.rs::a_network_onto_a_runtime_of_an_earlier_build_is_said_to_need_this_one` |
//! | a design whose controller's place a file took, in an experiment, said to `design --resume`, which writes no result | by hand: the experiment leaves it, runs the others, and says to run it again |
//! | braces in a frames directory were a pattern of ffmpeg's glob | `cli/replay.rs::the_frames_glob_matches_only_its_directory` |
//! | each-sensor texts written with a `floor` earlier builds refuse; filtered ones of version 1 | `fsm-format/tests/properties.rs::a_network_s_floor_inputs_are_said_by_its_version_and_its_text` |
//! | a PFSM of format version 2 was read and said to be of version 1 | the same |
//! | one's own CSV beginning with a report's columns was taken for a report's results | [`the_twentieth_probe_a_report_writes_only_over_its_own_files`] |
//! | a file put at `-o` between the checks and the design's start was recorded as the one to replace, and one put there between the last look and the write was replaced | by hand: without `--force` nothing is, and a controller where nothing was is made only if nothing is there (`files::create_controller`) |
//! | the ETA counted designs another process finished since the start | by hand |
//! | the golden files were only decoded, not encoded back to their bytes | `fsm-format/tests/golden.rs` |

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{epuck_runtime, import, temp_dir};
use hal::lockstep::{ClientMessage, PROTOCOL, ServerMessage, read_frame, write_frame};

/// The `gianduja` under test: this build's, or the one `GIANDUJA_UNDER_TEST` names (to check that
/// these tests catch the defects in an older build; `EPUCK_RUNTIME_UNDER_TEST` likewise).
fn gianduja_bin() -> PathBuf {
    std::env::var_os("GIANDUJA_UNDER_TEST").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_gianduja")), PathBuf::from)
}

fn runtime_bin() -> PathBuf {
    std::env::var_os("EPUCK_RUNTIME_UNDER_TEST").map_or_else(epuck_runtime, PathBuf::from)
}
/// Longest any refusal below may take (generous for a loaded machine; a hang is for ever).
const LIMIT: Duration = Duration::from_secs(60);
const EXPLORER: &str = "--nstates 1 --s0 0 --rwm0 5 --brd0 0";

/// Waits for `child` at most `limit`, killing it and failing the test if it is still running.
fn wait_limited(mut child: Child, limit: Duration, what: &str) -> Output {
    // Stdout may be a file or a device instead of a pipe.
    let stdout = child.stdout.take();
    let mut stderr = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut b = Vec::new();
        if let Some(mut stdout) = stdout {
            let _ = stdout.read_to_end(&mut b);
        }
        b
    });
    let err = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = stderr.read_to_end(&mut b);
        b
    });
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output { status, stdout: out.join().unwrap(), stderr: err.join().unwrap() }
}

/// Runs `program args` with stdin closed, within [`LIMIT`].
fn run(program: &Path, args: &[&str]) -> Output {
    let child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_limited(child, LIMIT, &format!("{} {}", program.display(), args.join(" ")))
}

fn gianduja(args: &[&str]) -> Output {
    run(&gianduja_bin(), args)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts a clean refusal: a non-zero exit that is not a panic's, and `needle` in the message.
#[track_caller]
fn refused(out: &Output, needle: &str) {
    let e = stderr(out);
    assert!(!out.status.success(), "accepted, expected a refusal naming {needle:?}\n{e}");
    assert_ne!(out.status.code(), Some(101), "a panic: {e}");
    assert!(out.status.code().is_some(), "killed by a signal: {e}");
    assert!(!e.contains("panicked"), "a panic: {e}");
    assert!(e.contains(needle), "the message does not say {needle:?}:\n{e}");
}

#[track_caller]
fn succeeded(out: &Output) {
    assert!(out.status.success(), "{}", stderr(out));
}

/// The built-in file `kind/name.toml` of sim-hal (missions, models), as text.
fn builtin(kind: &str, name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim-hal").join(kind).join(format!("{name}.toml"));
    std::fs::read_to_string(path).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// `text` with the line starting with `key` replaced by `line`.
fn with_line(text: &str, key: &str, line: &str) -> String {
    assert!(text.lines().any(|l| l.starts_with(key)), "no line {key}");
    text.lines().map(|l| if l.starts_with(key) { line } else { l }).collect::<Vec<_>>().join("\n") + "\n"
}

fn evaluate(controller: &str, mission: &str, model: &str) -> Output {
    gianduja(&["evaluate", controller, "--mission", mission, "--model", model, "--runs", "2", "--threads", "1"])
}

#[test]
fn item_01_bearing_perturbations_are_checked_and_never_hang() {
    let dir = temp_dir("hostile-01");
    // Attraction: it reads the packets, so every step draws bearing offsets.
    let controller = import(&dir, "c", "gianduja", "--nstates 1 --s0 4 --att0 3 --brd0 85");
    let model = builtin("models", "pseudo-reality");
    // A limit of 0 is no offset at all: it runs (the rejection loop of old never ended).
    let zero = write(&dir, "zero.toml", &with_line(&model, "limit_deg", "limit_deg = 0.0"));
    succeeded(&evaluate(&controller, "stop", &zero));
    let inf = write(&dir, "inf.toml", &with_line(&model, "std_dev_deg", "std_dev_deg = inf"));
    refused(&evaluate(&controller, "stop", &inf), "perturbation.rab_bearing.std_dev_deg");
    let negative = write(&dir, "neg.toml", &with_line(&model, "limit_deg", "limit_deg = -1.0"));
    refused(&evaluate(&controller, "stop", &negative), "perturbation.rab_bearing.limit_deg");
    // The same through a mission's [model] overrides.
    let mission =
        builtin("missions", "stop") + "\n[model.perturbation.rab_bearing]\nstd_dev_deg = inf\nlimit_deg = 0.0\n";
    let mission = write(&dir, "stop-inf.toml", &mission);
    refused(&evaluate(&controller, &mission, "pseudo-reality"), "std_dev_deg");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn item_02_outside_cycles_are_refused() {
    let dir = temp_dir("hostile-02");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let stop = builtin("missions", "stop");
    let cycle = stop.replace(
        "[[regions]]\nname = \"white-spot\"\ndisc = { center_m = [0.6, 0.8], radius_m = 0.1 }\n",
        "[[regions]]\nname = \"white-spot\"\noutside = \"other\"\n\n[[regions]]\nname = \"other\"\noutside = \"white-spot\"\n",
    );
    assert_ne!(cycle, stop);
    let mission = write(&dir, "cycle.toml", &cycle);
    refused(&evaluate(&controller, &mission, "design"), "outside");
    // A trace that embeds such a mission: replay refuses it too.
    let trace = dir.join("t.jsonl");
    let good = dir.join("good.jsonl");
    succeeded(&gianduja(&[
        "evaluate",
        &controller,
        "--mission",
        "stop",
        "--runs",
        "1",
        "--trace",
        good.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&good).unwrap();
    let (header, steps) = text.split_once('\n').unwrap();
    let mut header: serde_json::Value = serde_json::from_str(header).unwrap();
    header["mission"]["toml"] = serde_json::Value::String(cycle);
    std::fs::write(&trace, format!("{header}\n{steps}")).unwrap();
    let page = dir.join("page.html");
    refused(&gianduja(&["replay", trace.to_str().unwrap(), "-o", page.to_str().unwrap()]), "outside");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Starts `sim-serve` on any free port with `args`; returns it and its port.
fn serve(args: &[&str]) -> (Child, u16) {
    let mut child = Command::new(gianduja_bin())
        .args(["sim-serve", "--port", "0"])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = Vec::new();
    let stdout = child.stdout.as_mut().unwrap();
    let mut byte = [0u8; 1];
    while stdout.read(&mut byte).unwrap() == 1 && byte[0] != b'\n' {
        first.push(byte[0]);
    }
    let first = String::from_utf8(first).unwrap();
    let port = first.trim().rsplit(':').next().unwrap().parse().unwrap_or_else(|_| panic!("{first}"));
    (child, port)
}

/// Connects, says Hello, and returns the stream with the server's answer.
fn hello(port: u16) -> (TcpStream, ServerMessage) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write_frame(&mut s, &ClientMessage::Hello { protocol: PROTOCOL }).unwrap();
    let reply = read_frame(&mut s).expect("an answer to Hello within 10 s");
    (s, reply)
}

#[test]
fn item_03_a_reset_client_does_not_end_sim_serve() {
    let (server, port) = serve(&["--mission", "stop", "--join-timeout", "3"]);
    // Hello, then at once a reset (SO_LINGER 0 makes close send RST), before the server has
    // answered: "Connection reset by peer" used to end the whole session.
    for _ in 0..3 {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write_frame(&mut s, &ClientMessage::Hello { protocol: PROTOCOL }).unwrap();
        let linger = nix::libc::linger { l_onoff: 1, l_linger: 0 };
        nix::sys::socket::setsockopt(&s, nix::sys::socket::sockopt::Linger, &linger).unwrap();
        drop(s);
    }
    std::thread::sleep(Duration::from_millis(200));
    // The server still takes robots.
    let (_second, reply) = hello(port);
    assert!(matches!(reply, ServerMessage::Welcome { .. }), "{reply:?}");
    let out = wait_limited(server, LIMIT, "sim-serve");
    let e = stderr(&out);
    assert!(!out.status.success());
    assert!(e.contains("of 20 robots joined"), "it must end by its join timeout, not by the reset:\n{e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn item_04_a_trickling_client_cannot_hold_the_join_phase() {
    let (server, port) = serve(&["--mission", "stop", "--join-timeout", "2"]);
    let started = Instant::now();
    let trickler = std::thread::spawn(move || {
        let Ok(mut s) = TcpStream::connect(("127.0.0.1", port)) else { return };
        // A length prefix of 65536, then one byte a second.
        if s.write_all(&65536u32.to_le_bytes()).is_err() {
            return;
        }
        for _ in 0..30 {
            std::thread::sleep(Duration::from_secs(1));
            if s.write_all(&[0]).is_err() {
                return;
            }
        }
    });
    let out = wait_limited(server, LIMIT, "sim-serve");
    let took = started.elapsed();
    let e = stderr(&out);
    assert!(!out.status.success() && e.contains("only 0 of 20 robots joined"), "{e}");
    assert!(took < Duration::from_secs(10), "the join phase lasted {took:?} with a 2 s timeout");
    drop(trickler);
}

/// A plan whose two methods' results are written by hand (no design runs): the report of it.
fn fabricated_experiment(dir: &Path, name: &str, models: &[&str]) -> PathBuf {
    let root = dir.join("experiment");
    let designs = root.join("designs");
    std::fs::create_dir_all(&designs).unwrap();
    let quoted: Vec<String> = models.iter().map(|m| format!("{m:?}")).collect();
    std::fs::write(
        root.join("plan.toml"),
        format!(
            "name = {name:?}\nmethods = [\"chocolate\", \"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 2\n\
             budget = 1000\nseed = 1\nevaluations = 1\nmodels = [{}]\n",
            quoted.join(", ")
        ),
    )
    .unwrap();
    let mut id = 0;
    for method in ["chocolate", "gianduja"] {
        for index in 0..2 {
            let d = designs.join(format!("{id:04}-stop-{method}-{index}"));
            std::fs::create_dir_all(&d).unwrap();
            let string = if method == "chocolate" { "--nstates 1 --s0 0 --rwm0 5" } else { EXPLORER };
            let file = d.join("controller.gfsm");
            succeeded(&gianduja(&[
                "controller",
                "import",
                "--method",
                method,
                "--automode",
                string,
                "-o",
                file.to_str().unwrap(),
            ]));
            let scores: serde_json::Map<String, serde_json::Value> = models
                .iter()
                .enumerate()
                .map(|(k, m)| (m.to_string(), serde_json::json!([1000.0 * (id + k + 1) as f64])))
                .collect();
            let result = serde_json::json!({
                "id": id, "method": method, "mission": "stop", "index": index,
                "seed": hal::rng::derive_seed(1, id as u64), "budget": 1000,
                "controller": "controller.gfsm", "design_mean_score": 100.0, "scores": scores, "seconds": 1.0,
            });
            std::fs::write(d.join("result.json"), result.to_string()).unwrap();
            id += 1;
        }
    }
    root
}

#[test]
fn the_thirteenth_probe_named_fifos_as_inputs_and_a_full_stderr() {
    let dir = temp_dir("hostile-13");
    let fifo = dir.join("waits.gfsm");
    mkfifo(&fifo);
    let fifo = fifo.to_str().unwrap();
    refused(&gianduja(&["controller", "show", fifo]), "is a named FIFO, which would be waited on for a writer");
    refused(&run(&runtime_bin(), &["verify", fifo]), "is a named FIFO");
    let plan = dir.join("plan.toml");
    mkfifo(&plan);
    refused(&gianduja(&["experiment", plan.to_str().unwrap(), "-o", dir.join("x").to_str().unwrap()]), "named FIFO");
    // A standard error that cannot be written: the error is lost, the exit status is not, and
    // nothing panics.
    let full = |program: &Path, args: &[&str]| {
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::options().write(true).open("/dev/full").unwrap())
            .spawn()
            .unwrap();
        let started = Instant::now();
        while child.try_wait().unwrap().is_none() {
            assert!(started.elapsed() < LIMIT, "{} {}: a hang", program.display(), args.join(" "));
            std::thread::sleep(Duration::from_millis(20));
        }
        child.wait().unwrap().code()
    };
    assert_eq!(full(&runtime_bin(), &["verify", "missing.gfsm"]), Some(1));
    assert_eq!(full(&runtime_bin(), &["bogus"]), Some(2));
    assert_eq!(full(&gianduja_bin(), &["evaluate", "missing.gfsm", "--mission", "stop"]), Some(1));
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 0 --rwm0 5");
    assert_eq!(full(&runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "0.3", "-v"]), Some(0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_fourteenth_probe_logs_onto_controllers_shared_status_files_and_writes_under_a_design() {
    let dir = temp_dir("hostile-14");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let before = std::fs::read(&controller).unwrap();
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let design = |extra: &[&str]| {
        let base = ["design", "--mission", "stop", "--method", "chocolate", "--budget", "1350", "--threads", "1"];
        gianduja(&[&base[..], extra].concat())
    };
    // A log onto a controller (or a checkpoint) replaced it without a word; --force does not
    // make it a log.
    refused(&design(&["-o", &at("new.gfsm"), "--log", &controller]), "is not a design's log");
    refused(&design(&["-o", &at("new.gfsm"), "--log", &controller, "--force"]), "is not a design's log");
    assert_eq!(std::fs::read(&controller).unwrap(), before, "the controller was written over");
    // A checkpoint onto a controller was taken for a checkpoint to resume.
    refused(&design(&["-o", &at("new.gfsm"), "--checkpoint", &controller]), "is not a design's checkpoint");
    // A finished design's checkpoint is gone: the resume says why.
    refused(&gianduja(&["design", "--resume", &format!("{controller}.checkpoint")]), "has probably finished");
    // A log given by name that is another design's log is not emptied without --force; a trace
    // (JSON lines too) is no design's log at all.
    let earlier_log = at("earlier.log");
    std::fs::write(&earlier_log, "{\"iteration\":1,\"used\":90}\n").unwrap();
    refused(&design(&["-o", &at("new.gfsm"), "--log", &earlier_log]), "holds an earlier design's log");
    let trace = at("trace.jsonl");
    std::fs::write(&trace, "{\"format\":\"gianduja-trace\"}\n").unwrap();
    refused(&design(&["-o", &at("new.gfsm"), "--log", &trace, "--force"]), "is not a design's log");
    // A kernel's file says it is empty and is not (twenty-second probe: the records went into it).
    refused(&design(&["-o", &at("new.gfsm"), "--log", "/proc/version"]), "is not a design's log");
    // Two robots' runs onto one status file took turns in it (and `swarm stop` stopped one).
    let status = at("status.toml");
    let quiet = |program: PathBuf, args: &[&str]| {
        Command::new(program).args(args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null()).spawn()
    };
    let first =
        quiet(runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "30", "--status", &status])
            .unwrap();
    let started = Instant::now();
    while !std::fs::read_to_string(&status).is_ok_and(|t| t.contains("state = \"running\"")) {
        assert!(started.elapsed() < LIMIT, "the first run never ran");
        std::thread::sleep(Duration::from_millis(20));
    }
    let second =
        run(&runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "1", "--status", &status]);
    refused(&second, "is written by another epuck-runtime that is still running");
    // A controller written where a design is writing its own was replaced by it at its end.
    let (designed, shared) = (at("designed.gfsm"), at("shared.log"));
    let long = ["design", "--mission", "stop", "--method", "gianduja", "--budget", "200000", "--threads", "1"];
    let running = quiet(gianduja_bin(), &[&long[..], &["-o", &designed, "--log", &shared]].concat()).unwrap();
    while !dir.join("designed.gfsm.lock").exists() {
        assert!(started.elapsed() < LIMIT, "the design never took its lock");
        std::thread::sleep(Duration::from_millis(20));
    }
    refused(&gianduja(&["controller", "convert", &controller, &at("designed.gfsm")]), "is locked by");
    // Two designs of two outputs shared one log, its lines interleaved.
    refused(&design(&["-o", &at("other.gfsm"), "--log", &at("shared.log"), "--force"]), "is being written by");
    for mut child in [first, running] {
        child.kill().unwrap();
        child.wait().unwrap();
    }
    // What a killed process left mid-write is removed by the next write of that file, once it is
    // a minute old and its process is gone (no process has an id above 2²² on Linux).
    let host: String = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-')
        .take(16)
        .collect();
    let aged = |name: String| {
        let path = dir.join(name);
        let file = std::fs::File::create(&path).unwrap();
        file.set_modified(std::time::SystemTime::now() - Duration::from_secs(120)).unwrap();
        path
    };
    let left = aged(format!(".c.gfsm.tmp-{host}-4194305-0"));
    let claim = aged(format!(".c.gfsm.lock.claim-{host}-4194305-0-0"));
    // Another host's may be a live write there (a shared disk): it stays.
    let elsewhere = aged(".c.gfsm.tmp-elsewhere0-4194305-0".to_string());
    let fresh = dir.join(format!(".c.gfsm.tmp-{host}-4194305-1"));
    std::fs::File::create(&fresh).unwrap();
    succeeded(&gianduja(&["controller", "convert", &controller, &controller.replace("c.gfsm", "copy.gfsm")]));
    succeeded(&gianduja(&[
        "controller",
        "import",
        "--method",
        "gianduja",
        "--automode",
        EXPLORER,
        "-o",
        &controller,
        "--force",
    ]));
    assert!(!left.exists() && !claim.exists(), "a dead process's temporary or claim was left");
    assert!(fresh.exists(), "a temporary of a minute ago may be a live write's");
    assert!(elsewhere.exists(), "another host's temporary was removed");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The files under `dir` (at any depth) whose names are those of an atomic write's temporary.
fn temporaries_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            found.extend(temporaries_under(&path));
        } else if path.file_name().unwrap().to_string_lossy().contains(".tmp-") {
            found.push(path);
        }
    }
    found
}

#[test]
fn the_twelfth_probe_an_interrupted_report_leaves_no_temporary_file() {
    use std::os::unix::process::ExitStatusExt as _;
    let dir = temp_dir("hostile-12-report");
    let root = fabricated_experiment(&dir, "signals", &["design"]);
    succeeded(&gianduja(&["report", root.to_str().unwrap()]));
    // Signals at moments from the start to past the end: wherever one lands, no temporary
    // stays, and the report ends as the signal ends a process.
    let mut ended_by_signal = 0;
    for k in 0..24u64 {
        let child = Command::new(gianduja_bin())
            .args(["report", root.to_str().unwrap()])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(2 * k));
        let signal = if k % 2 == 0 { "-TERM" } else { "-INT" };
        let _ = Command::new("kill").args([signal, &child.id().to_string()]).status();
        let out = wait_limited(child, LIMIT, "an interrupted report");
        if let Some(number) = out.status.signal() {
            assert!([2, 15].contains(&number), "{:?}", out.status);
            ended_by_signal += 1;
        }
        let left = temporaries_under(&root);
        assert!(left.is_empty(), "after {signal} at {} ms: {left:?}\n{}", 2 * k, stderr(&out));
    }
    assert!(ended_by_signal > 0, "no report was interrupted: the test saw nothing");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn item_06_and_11_reports_escape_names_and_take_model_paths() {
    let dir = temp_dir("hostile-06");
    let model = write(&dir, "x.toml", &builtin("models", "design"));
    let relative = format!("../{}", Path::new(&model).file_name().unwrap().to_string_lossy());
    let root = fabricated_experiment(&dir, "<script>alert(1)</script> & co", &["design", &relative]);
    let out = gianduja(&["report", root.to_str().unwrap()]);
    succeeded(&out);
    let html = std::fs::read_to_string(root.join("report.html")).unwrap();
    assert!(!html.contains("<script>alert(1)"), "the plan's name went raw into the page");
    assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"));
    // The model given as a path got a figure whose name has no `/`.
    let figures: Vec<String> = std::fs::read_dir(root.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(figures.iter().any(|f| f.starts_with("friedman-") && f.contains("x-toml")), "{figures:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reports_refuse_a_result_held_twice_and_say_which_controller_is_missing() {
    let dir = temp_dir("hostile-twice");
    let root = fabricated_experiment(&dir, "twice", &["design"]);
    let designs = root.join("designs");
    let copy = designs.join("zzz-copy");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(designs.join("0000-stop-chocolate-0/result.json"), copy.join("result.json")).unwrap();
    refused(&gianduja(&["report", root.to_str().unwrap()]), "both hold the result of design 0");
    std::fs::remove_dir_all(&copy).unwrap();
    // A design's directory renamed by hand: its result was found, its controller was not.
    let (own, renamed) = (designs.join("0000-stop-chocolate-0"), designs.join("0000-renamed"));
    std::fs::rename(&own, &renamed).unwrap();
    let e = stderr(&gianduja(&["report", root.to_str().unwrap()]));
    assert!(e.contains("0000-renamed/result.json holds the result of design 0") && e.contains("move it back"), "{e}");
    std::fs::rename(&renamed, &own).unwrap();
    std::fs::remove_file(designs.join("0001-stop-chocolate-1/controller.gfsm")).unwrap();
    // Found by the eighth probe: a controller of another method swapped in was shown as the design's.
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/golden/evocom2-v1.gfsm");
    let swapped = designs.join("0000-stop-chocolate-0/controller.gfsm");
    std::fs::copy(&golden, &swapped).unwrap();
    let out = gianduja(&["report", root.to_str().unwrap()]);
    succeeded(&out);
    let e = stderr(&out);
    assert!(e.contains("0001-stop-chocolate-1/controller.gfsm") && e.contains("leaves design 1 out"), "{e}");
    assert!(e.contains("its method is evocom2, design 0's is chocolate") && e.contains("leaves design 0 out"), "{e}");
    // Found by the eighth probe: a figure that could not be written was "Is a directory" after
    // results.csv and other figures were; an earlier report's figures stayed beside the new.
    let figures = root.join("figures");
    std::fs::remove_file(root.join("results.csv")).unwrap();
    std::fs::remove_file(figures.join("boxplot-stop.png")).unwrap();
    std::fs::create_dir(figures.join("boxplot-stop.png")).unwrap();
    refused(&gianduja(&["report", root.to_str().unwrap()]), "figures/boxplot-stop.png is a directory");
    assert!(!root.join("results.csv").exists(), "written before the refusal");
    std::fs::remove_dir(figures.join("boxplot-stop.png")).unwrap();
    // An earlier report's diagram of a design gone since (a drawing of its own, as a report
    // removes only those).
    let drawn = std::fs::read_dir(&figures).unwrap().flatten().map(|e| e.path()).find(|p| {
        p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("controller-") && n.ends_with(".svg"))
    });
    std::fs::copy(drawn.expect("a diagram drawn"), figures.join("controller-0099.svg")).unwrap();
    std::fs::write(figures.join("notes.txt"), "mine").unwrap();
    std::fs::write(figures.join("controller-0003-annotated.svg"), "<svg/>").unwrap();
    std::fs::write(figures.join("boxplot-stop.annotated.png"), "mine").unwrap();
    succeeded(&gianduja(&["report", root.to_str().unwrap()]));
    assert!(!figures.join("controller-0099.svg").exists(), "a figure of no design of this report");
    assert!(figures.join("notes.txt").exists() && figures.join("controller-0003-annotated.svg").exists());
    assert!(figures.join("boxplot-stop.annotated.png").exists(), "no report writes that name");
    assert!(figures.join("boxplot-stop.png").is_file());
    let left: Vec<String> = std::fs::read_dir(&figures)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // Found by the eighteenth probe: a `report.md` that links to a plan was written through.
    let plan = write(&dir, "plan-outside.toml", "name = \"p\"\n");
    std::fs::remove_file(root.join("report.md")).unwrap();
    std::os::unix::fs::symlink(&plan, root.join("report.md")).unwrap();
    refused(&gianduja(&["report", root.to_str().unwrap()]), "report.md is a symbolic link");
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "name = \"p\"\n");
    std::fs::remove_file(root.join("report.md")).unwrap();
    // A figures "directory" that is a file, and a directory that does not exist, are named.
    std::fs::remove_dir_all(root.join("figures")).unwrap();
    std::fs::write(root.join("figures"), "").unwrap();
    refused(&gianduja(&["report", root.to_str().unwrap()]), "cannot create the figures' directory");
    let missing = dir.join("nowhere");
    refused(&gianduja(&["report", missing.to_str().unwrap()]), "nowhere: no such directory");
    // A `designs` that is a file is named, not taken for an experiment with no designs yet.
    std::fs::remove_dir_all(&designs).unwrap();
    std::fs::write(&designs, "").unwrap();
    refused(&gianduja(&["report", root.to_str().unwrap()]), "cannot list the designs");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

/// Reads everything written to the FIFO at `path`, on a thread.
fn drain(path: &Path) -> std::thread::JoinHandle<Vec<u8>> {
    let path = path.to_path_buf();
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        std::fs::File::open(&path).unwrap().read_to_end(&mut bytes).unwrap();
        bytes
    })
}

/// What the reader of [`drain`] got, once the writer is done. If the writer never opened the
/// FIFO (it replaced it, say), the reader is still waiting in `open`: open it for writing once,
/// without blocking, so that the reader sees an empty stream instead of waiting for ever.
fn drained(path: &Path, reader: std::thread::JoinHandle<Vec<u8>>) -> Vec<u8> {
    std::thread::sleep(Duration::from_millis(100));
    if !reader.is_finished() {
        use std::os::unix::fs::OpenOptionsExt;
        let _ = std::fs::OpenOptions::new().write(true).custom_flags(nix::libc::O_NONBLOCK).open(path);
    }
    reader.join().unwrap()
}

fn is_fifo(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).unwrap().file_type().is_fifo()
}

#[test]
fn item_07_special_files_are_written_to_not_replaced() {
    let dir = temp_dir("hostile-07");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // `controller convert` into a FIFO: its reader gets the text, and the FIFO stays.
    let fifo = dir.join("out.toml");
    mkfifo(&fifo);
    let reader = drain(&fifo);
    succeeded(&gianduja(&["controller", "convert", &controller, fifo.to_str().unwrap()]));
    assert!(is_fifo(&fifo), "the FIFO was replaced");
    let got = drained(&fifo, reader);
    let file = dir.join("plain.toml");
    succeeded(&gianduja(&["controller", "convert", &controller, file.to_str().unwrap()]));
    assert_eq!(got, std::fs::read(&file).unwrap());
    // A trace into a FIFO, likewise.
    let trace = dir.join("trace.jsonl");
    mkfifo(&trace);
    let reader = drain(&trace);
    succeeded(&gianduja(&[
        "evaluate",
        &controller,
        "--mission",
        "stop",
        "--runs",
        "1",
        "--trace",
        trace.to_str().unwrap(),
    ]));
    assert!(is_fifo(&trace), "the FIFO was replaced");
    let got = String::from_utf8(drained(&trace, reader)).unwrap();
    assert!(got.starts_with('{') && got.contains("gianduja-trace"), "{}", &got[..got.len().min(200)]);
    // A directory is refused, not replaced.
    let target = dir.join("adir.toml");
    std::fs::create_dir(&target).unwrap();
    refused(&gianduja(&["controller", "convert", &controller, target.to_str().unwrap()]), "adir.toml");
    assert!(target.is_dir());
    // /dev/full: the write fails and says so (the device is left alone).
    if Path::new("/dev/full").exists() {
        let out = gianduja(&["evaluate", &controller, "--mission", "stop", "--runs", "1", "--trace", "/dev/full"]);
        refused(&out, "/dev/full");
        assert!(!std::fs::symlink_metadata("/dev/full").unwrap().is_file());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn score_tracking(file: &str) -> Output {
    gianduja(&["score-tracking", "--mission", "stop", file])
}

#[test]
fn item_08_empty_or_truncated_tracking_files_are_errors() {
    let dir = temp_dir("hostile-08");
    refused(&score_tracking(&write(&dir, "empty.csv", "")), "empty.csv");
    refused(&score_tracking(&write(&dir, "header.csv", "step,robot,x_m,y_m\n")), "no positions");
    // Two steps of a 1200-step mission: truncated.
    let mut short = String::from("step,robot,x_m,y_m\n");
    for step in 1..=2 {
        for robot in 0..20 {
            short.push_str(&format!("{step},{robot},0.1,{}\n", f64::from(robot) / 10.0));
        }
    }
    let out = score_tracking(&write(&dir, "short.csv", &short));
    refused(&out, "short.csv");
    refused(&out, "has 2 steps, mission stop lasts 1200");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn item_09_robot_users_and_hosts_cannot_be_ssh_options() {
    let dir = temp_dir("hostile-09");
    for (field, value) in [
        ("user", "-oProxyCommand=touch /tmp/pwned"),
        ("host", "-oProxyCommand=x"),
        ("name", "-epuck01"),
        ("user", "a b"),
    ] {
        let mut entry = std::collections::BTreeMap::from([
            ("name", "epuck01".to_string()),
            ("host", "127.0.0.1".to_string()),
            ("user", "pi".to_string()),
        ]);
        entry.insert(field, value.to_string());
        let toml: String = entry.iter().map(|(k, v)| format!("{k} = {v:?}\n")).collect();
        let robots = write(&dir, "robots.toml", &format!("[[robots]]\nid = 1\n{toml}"));
        let out = gianduja(&["swarm", "status", "--robots", &robots]);
        refused(&out, field);
        assert!(String::from_utf8_lossy(&out.stdout).is_empty(), "nothing may be tried on any robot");
    }
    assert!(!Path::new("/tmp/pwned").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `gianduja irace export` of Gianduja on `mission` into `scenario`, with `extra` options.
fn irace_export(mission: &str, extra: &[&str], scenario: &Path) -> Output {
    let mut args = vec!["irace", "export", "--method", "gianduja", "--mission", mission];
    args.extend_from_slice(extra);
    args.push(scenario.to_str().unwrap());
    gianduja(&args)
}

#[test]
fn item_10_names_that_would_inject_r_are_refused() {
    let dir = temp_dir("hostile-10");
    let name = dir.join("m\nsystem(\"touch pwned\")\n.toml");
    std::fs::write(&name, builtin("missions", "stop")).unwrap();
    let out = irace_export(name.to_str().unwrap(), &[], &dir.join("scenario"));
    refused(&out, "mission");
    assert!(!dir.join("scenario").join("scenario.txt").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn item_12_absurd_numbers_are_refused_at_parse_time() {
    let dir = temp_dir("hostile-12");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let huge = "18446744073709551615";
    for runs in [huge, "4000000000"] {
        refused(&gianduja(&["evaluate", &controller, "--mission", "stop", "--runs", runs]), "--runs");
    }
    refused(&gianduja(&["design", "--mission", "stop", "--method", "gianduja", "--budget", huge]), "--budget");
    let plan = write(
        &dir,
        "plan.toml",
        "methods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 4294967295\nbudget = 2000\nseed = 1\n",
    );
    refused(&gianduja(&["experiment", &plan, "-o", dir.join("e").to_str().unwrap()]), "designs");
    let track = write(&dir, "t.csv", "step,robot,x_m,y_m\n4294967295,4294967295,0,0\n");
    refused(&score_tracking(&track), "t.csv");
    for (flag, value) in [
        ("--join-timeout", "nan"),
        ("--join-timeout", "inf"),
        ("--join-timeout", "-1"),
        ("--step-timeout", "-1"),
        ("--step-timeout", "0"),
    ] {
        refused(&gianduja(&["sim-serve", "--mission", "stop", "--port", "0", &format!("{flag}={value}")]), flag);
    }
    let runtime = runtime_bin();
    let out = run(&runtime, &["run", &controller, "--backend", "sim=127.0.0.1:9", "--timeout", "inf"]);
    refused(&out, "--timeout");
    assert_eq!(out.status.code(), Some(2), "bad usage");
    // Found by the nineteenth probe: a seed past 64 bits was "too large to fit in target type".
    let past = "18446744073709551616";
    let range = "expected a whole number from 0 to 18446744073709551615";
    refused(&gianduja(&["evaluate", &controller, "--mission", "stop", "--seed", past]), range);
    refused(&gianduja(&["sim-serve", "--mission", "stop", "--port", "0", "--run", past]), range);
    refused(&run(&runtime, &["run", &controller, "--backend", "null", "--seed", past]), range);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn item_13_nonsense_in_files_is_refused() {
    let dir = temp_dir("hostile-item-13");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let stop = builtin("missions", "stop");
    let missions = [
        ("apothem", stop.replace("kind = \"dodecagon\"", "kind = \"dodecagon\"\napothem_m = inf"), "apothem"),
        ("centre", stop.replace("center_m = [0.6, 0.8]", "center_m = [nan, 0.8]"), "center_m"),
        ("radius", stop.replace("radius_m = 0.1", "radius_m = nan"), "radius_m"),
        ("constant", with_line(&stop, "constant = 48000", "constant = nan"), "constant"),
        (
            "twice",
            stop.replace(
                "[[floor]]",
                "[[regions]]\nname = \"white-spot\"\ndisc = { center_m = [0.0, 0.0], radius_m = 0.1 }\n\n[[floor]]",
            ),
            "white-spot",
        ),
    ];
    for (name, text, needle) in missions {
        let path = write(&dir, &format!("{name}.toml"), &text);
        refused(&evaluate(&controller, &path, "design"), needle);
    }
    let band = stop.replace(
        "[[floor]]",
        "[[regions]]\nname = \"band\"\nband = { point_m = [0.0, 0.0], normal = [0.0, 1.0], width_m = nan }\n\n[[floor]]",
    );
    refused(&evaluate(&controller, &write(&dir, "band.toml", &band), "design"), "width_m");
    let light = with_line(&builtin("missions", "decision"), "intensity", "intensity = nan");
    refused(&evaluate(&controller, &write(&dir, "light.toml", &light), "design"), "intensity");
    let model = builtin("models", "pseudo-reality");
    let scale = write(&dir, "scale.toml", &with_line(&model, "scale_cm", "scale_cm = nan"));
    refused(&evaluate(&controller, "stop", &scale), "scale_cm");
    let speed = write(&dir, "speed.toml", &with_line(&model, "scale_m_s", "scale_m_s = inf"));
    refused(&evaluate(&controller, "stop", &speed), "scale_m_s");
    // Controllers: text version 0, two method lines, a key twice, /dev/zero.
    let text = dir.join("c.toml");
    succeeded(&gianduja(&["controller", "convert", &controller, text.to_str().unwrap()]));
    let zero = write(&dir, "zero.toml", &format!("version = 0\n{}", std::fs::read_to_string(&text).unwrap()));
    refused(&evaluate(&zero, "stop", "design"), "version 0");
    let two = write(&dir, "two.automode", &format!("# method: gianduja\n# method: chocolate\n{EXPLORER}\n"));
    refused(&evaluate(&two, "stop", "design"), "two `# method:` lines");
    let twice = write(&dir, "twice.automode", "# method: gianduja\n--nstates 1 --s0 2 --rep0 1 --brd0 0 --rep0 4\n");
    refused(&evaluate(&twice, "stop", "design"), "`--rep0` is given twice");
    if Path::new("/dev/zero").exists() {
        let endless = dir.join("endless.gfsm");
        std::os::unix::fs::symlink("/dev/zero", &endless).unwrap();
        refused(&evaluate(endless.to_str().unwrap(), "stop", "design"), "longer than");
        refused(&run(&runtime_bin(), &["verify", endless.to_str().unwrap()]), "longer than");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn item_14_messages_say_what_happened_once() {
    let dir = temp_dir("hostile-item-14");
    // A chain that repeated itself: "at most 4: state 0: 5 outgoing ...".
    let controller = import(&dir, "c", "chocolate", "--nstates 2 --s0 1 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.3 --s1 1");
    let text = dir.join("c.toml");
    succeeded(&gianduja(&["controller", "convert", &controller, text.to_str().unwrap()]));
    let t = std::fs::read_to_string(&text).unwrap();
    let (head, tail) = t.split_at(t.find("[[state.transition]]").unwrap());
    let (block, rest) = tail.split_at(tail.find("[[state]]").unwrap());
    let five = write(&dir, "five.toml", &format!("{head}{}{rest}", block.repeat(5)));
    let out = evaluate(&five, "stop", "design");
    refused(&out, "5 outgoing transitions");
    assert_eq!(stderr(&out).matches("5 outgoing transitions").count(), 1, "{}", stderr(&out));
    // A duration shorter than a step says so.
    let short = with_line(&builtin("missions", "stop"), "duration_s", "duration_s = 0.04");
    let out = evaluate(&controller, &write(&dir, "short.toml", &short), "design");
    refused(&out, "duration_s");
    assert!(!stderr(&out).contains("expected a positive duration"), "{}", stderr(&out));
    // A simulator that never answers: a timeout in words, not "Resource temporarily unavailable".
    let silent = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = silent.local_addr().unwrap().port();
    let keep = std::thread::spawn(move || {
        let (connection, _) = silent.accept().unwrap();
        std::thread::sleep(Duration::from_secs(5));
        drop(connection);
    });
    let out =
        run(&runtime_bin(), &["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}"), "--timeout", "1"]);
    refused(&out, "within 1.0 s");
    assert!(!stderr(&out).contains("os error"), "{}", stderr(&out));
    keep.join().unwrap();
    // Another kind of server (here one answering as HTTP does) is named as such.
    let web = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = web.local_addr().unwrap().port();
    let keep = std::thread::spawn(move || {
        let (mut connection, _) = web.accept().unwrap();
        let _ = std::io::Write::write_all(&mut connection, b"HTTP/1.1 400 Bad Request\r\n\r\n");
        std::thread::sleep(Duration::from_millis(500));
    });
    let out =
        run(&runtime_bin(), &["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}"), "--timeout", "5"]);
    refused(&out, "does not speak the lockstep protocol; is it a `gianduja sim-serve`?");
    keep.join().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn outputs_never_replace_the_file_they_read() {
    let dir = temp_dir("hostile-same");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let before = std::fs::read(&controller).unwrap();
    refused(&gianduja(&["controller", "show", &controller, "--svg", &controller]), "are the same file");
    refused(&gianduja(&["controller", "convert", &controller, &controller]), "are the same file");
    // Two names of one file (a hard link) are one file too.
    let hard = dir.join("hard.gfsm");
    std::fs::hard_link(&controller, &hard).unwrap();
    refused(&gianduja(&["controller", "convert", &controller, hard.to_str().unwrap()]), "are the same file");
    let string = write(&dir, "s.automode", &format!("# method: gianduja\n{EXPLORER}\n"));
    refused(&gianduja(&["controller", "import", "--method", "gianduja", &string, "-o", &string]), "are the same file");
    assert_eq!(std::fs::read(&controller).unwrap(), before, "the controller was written over");
    let png = dir.join("drawing.png");
    refused(
        &gianduja(&["controller", "show", &controller, "--svg", png.to_str().unwrap()]),
        "this output is an SVG drawing; name it .svg",
    );
    assert!(!png.exists());
    // Another's SVG (a report's figure) is not replaced; a drawing of `show` is.
    let figure = write(&dir, "figure.svg", "<svg xmlns=\"http://www.w3.org/2000/svg\"><circle r=\"9\"/></svg>\n");
    refused(&gianduja(&["controller", "show", &controller, "--svg", &figure]), "is not a drawing of `controller show`");
    assert!(std::fs::read_to_string(&figure).unwrap().contains("<circle"), "the figure was written over");
    let drawing = dir.join("drawing.svg");
    for _ in 0..2 {
        succeeded(&gianduja(&[
            "controller",
            "show",
            &controller,
            "--svg",
            drawing.to_str().unwrap(),
            "--renderer",
            "own",
        ]));
    }
    let trace = dir.join("t.html");
    let out = gianduja(&[
        "evaluate",
        &controller,
        "--mission",
        "stop",
        "--runs",
        "1",
        "--threads",
        "1",
        "--trace",
        dir.join("t.jsonl").to_str().unwrap(),
    ]);
    succeeded(&out);
    std::fs::copy(dir.join("t.jsonl"), &trace).unwrap();
    let text = std::fs::read(&trace).unwrap();
    refused(&gianduja(&["replay", trace.to_str().unwrap(), "-o", trace.to_str().unwrap()]), "are the same file");
    assert_eq!(std::fs::read(&trace).unwrap(), text, "the trace was written over");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_output_named_dash_is_refused_not_made() {
    // Left from the probes: `evaluate --trace -` and `replay -o -` made a file named `-` (and
    // said "wrote ... to -"); `--status -` and `--steps -` of the robot likewise.
    let dir = temp_dir("hostile-dash");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let in_dir = |program: PathBuf, args: &[&str]| run_in(&program, &dir, args);
    let evaluate = ["evaluate", &controller, "--mission", "stop", "--runs", "1", "--threads", "1"];
    refused(&in_dir(gianduja_bin(), &[&evaluate[..], &["--trace", "-"]].concat()), "--trace -: `-` is no file name");
    refused(&in_dir(gianduja_bin(), &[&evaluate[..], &["--replay", "-"]].concat()), "/dev/stdout");
    succeeded(&in_dir(gianduja_bin(), &[&evaluate[..], &["--trace", "t.jsonl"]].concat()));
    refused(&in_dir(gianduja_bin(), &["replay", "t.jsonl", "-o", "-"]), "-o -: `-` is no file name");
    refused(&in_dir(gianduja_bin(), &["controller", "convert", &controller, "-"]), "-: a controller file's form");
    for flag in ["--status", "--steps"] {
        let out = in_dir(runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "1", flag, "-"]);
        refused(&out, &format!("{flag} -: `-` is no file name"));
    }
    assert!(!dir.join("-").exists(), "a file named - was made");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn binary_files_are_refused_from_their_first_bytes() {
    let dir = temp_dir("hostile-binary");
    let nul = write(&dir, "nul.csv", "step,robot,x_m,y_m\n\0\0\0\n");
    refused(&score_tracking(&nul), "not a text file");
    if Path::new("/dev/zero").exists() {
        let start = Instant::now();
        refused(&score_tracking("/dev/zero"), "not a text file");
        let checkpoint = dir.join("zero.checkpoint");
        std::os::unix::fs::symlink("/dev/zero", &checkpoint).unwrap();
        refused(&gianduja(&["design", "--resume", checkpoint.to_str().unwrap()]), "wrong magic bytes");
        // Read 4 KiB, not 4 GiB (which took seconds and as many gigabytes of memory).
        assert!(start.elapsed() < Duration::from_secs(30), "{:?}", start.elapsed());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn repeated_runtime_options_are_refused() {
    let dir = temp_dir("hostile-repeated");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let twice = |args: &[&str], needle: &str| {
        let mut all = vec!["run", controller.as_str()];
        all.extend_from_slice(args);
        refused(&run(&runtime_bin(), &all), needle);
    };
    twice(&["--backend", "null", "--backend", "epuck", "--duration", "0.5"], "--backend is given more than once");
    twice(&["--backend", "null", "--duration", "0.5", "--duration", "1"], "--duration is given more than once");
    twice(&["--backend", "null", "--duration", "0.5", "-v", "-q"], "-v and -q cannot be used together");
    // A missing controller is named as missing, whatever its extension.
    refused(&run(&runtime_bin(), &["verify", "/nonexistent/c.png"]), "/nonexistent/c.png: no such file");
    // A single -q, and -vv, are still fine.
    succeeded(&run(&runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "0.2", "-q"]));
    succeeded(&run(&runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "0.2", "-vv"]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reports_refuse_results_the_plan_would_not_have_written() {
    let dir = temp_dir("hostile-results");
    let root = fabricated_experiment(&dir, "edited", &["design"]);
    let file = root.join("designs/0001-stop-chocolate-1/result.json");
    let original = std::fs::read_to_string(&file).unwrap();
    let edit = |change: &dyn Fn(&mut serde_json::Value)| {
        let mut result: serde_json::Value = serde_json::from_str(&original).unwrap();
        change(&mut result);
        std::fs::write(&file, result.to_string()).unwrap();
        gianduja(&["report", root.to_str().unwrap()])
    };
    refused(&edit(&|r| r["budget"] = 5.into()), "designed with 5 simulations, the plan says 1000");
    refused(&edit(&|r| r["seed"] = 1.into()), "designed with seed 1");
    refused(&edit(&|r| r["scores"]["design"] = serde_json::json!([1.0, 2.0])), "2 runs under `design`");
    refused(&edit(&|r| r["scores"]["design"] = serde_json::json!([])), "0 runs under `design`");
    refused(&edit(&|r| r["scores"] = serde_json::json!({})), "no scores under `design`");
    refused(&edit(&|r| r["scores"]["<b>m</b>"] = serde_json::json!([1.0])), "a model the plan does not evaluate in");
    refused(&edit(&|r| r["seconds"] = (-5.0).into()), "not a design's");
    // A revision of the optimisers from before they were recorded is not any build's.
    refused(&edit(&|r| r["optimisers"] = 2.into()), "records optimisers of revision 2, which no build writes");
    refused(&edit(&|r| r["optimisers"] = (-1).into()), "integer `-1`, expected a whole number from 0");
    // Left from the eighth probe: a field no design writes (a typo, another tool's) was ignored.
    refused(&edit(&|r| r["design_mean_scores"] = 1.0.into()), "unknown field `design_mean_scores`");
    // Found by the sixth probe: the report followed a controller path out of the experiment.
    for path in ["../../../../etc/passwd", "/etc/passwd", "..", "sub/controller.gfsm", "other.gfsm"] {
        refused(&edit(&|r| r["controller"] = path.into()), "every design's is controller.gfsm");
    }
    // The robots' schedule reads the results too (found by the thirteenth session's review: it
    // read `../../x` as design 1's controller). Its plan must be one an experiment may run.
    let plan = root.join("plan.toml");
    std::fs::write(&plan, std::fs::read_to_string(&plan).unwrap().replace("budget = 1000", "budget = 1400")).unwrap();
    let runnable = original.replace("\"budget\":1000", "\"budget\":1400");
    std::fs::write(&file, runnable.replace("\"controller.gfsm\"", "\"../../x.gfsm\"")).unwrap();
    let schedule = |plan: &Path| {
        gianduja(&["experiment", plan.to_str().unwrap(), "-o", root.to_str().unwrap(), "--robot-schedule"])
    };
    refused(&schedule(&plan), "names its controller \"../../x.gfsm\": every design's is controller.gfsm");
    std::fs::write(&file, &runnable).unwrap();
    succeeded(&schedule(&plan));
    std::fs::write(&plan, std::fs::read_to_string(&plan).unwrap().replace("budget = 1400", "budget = 1000")).unwrap();
    // Real-robot runs, imported later, may number anything but none.
    succeeded(&edit(&|r| r["scores"]["real"] = serde_json::json!([1.0, 2.0, 3.0])));
    refused(&edit(&|r| r["scores"]["real"] = serde_json::json!([])), "empty list of real-robot runs");
    std::fs::write(&file, &original).unwrap();
    succeeded(&gianduja(&["report", root.to_str().unwrap()]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missions_and_tracked_runs_that_cannot_be_are_refused() {
    let dir = temp_dir("hostile-impossible");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let beacon_stop = builtin("missions", "beacon-stop");
    let beacon_decision = builtin("missions", "beacon-decision");
    let stop = builtin("missions", "stop");
    let missions = [
        ("late", with_line(&beacon_stop, "duration_s", "duration_s = 50"), "the beacon would not speak"),
        ("switch", with_line(&beacon_decision, "switch_step", "switch_step = 5000"), "beacon.switch_step = 5000"),
        ("away", with_line(&beacon_stop, "position_m = [0.0, 0.5]", "position_m = [100.0, 0.5]"), "outside the arena"),
        ("between", with_line(&stop, "duration_s", "duration_s = 0.15"), "a whole number of control steps"),
        ("long", stop.replace("center_m = [0.6, 0.8]", "center_m = [0.6, 0.8, 0.5]"), "a list of 2 numbers"),
    ];
    for (name, text, needle) in missions {
        let path = write(&dir, &format!("{name}.toml"), &text);
        refused(&evaluate(&controller, &path, "design"), needle);
    }
    // A tracked run of a beacon mission whose beacon started where the mission never starts it,
    // or a beacon start for a mission without a beacon.
    let mut csv = String::from("step,robot,x_m,y_m\n");
    for step in 1..=1200 {
        for robot in 0..20 {
            csv.push_str(&format!("{step},{robot},{},0.0\n", f64::from(robot) / 20.0 - 0.5));
        }
    }
    let track = write(&dir, "track.csv", &csv);
    let tracked = |mission: &str, start: &str| {
        gianduja(&["score-tracking", "--mission", mission, "--case", "black", "--beacon-start", start, &track])
    };
    refused(&tracked("beacon-stop", "99999"), "outside the steps mission beacon-stop draws it from, 400 to 599");
    refused(&tracked("beacon-stop", "0"), "400 to 599");
    succeeded(&tracked("beacon-stop", "450"));
    let out = gianduja(&["score-tracking", "--mission", "stop", "--beacon-start", "5", &track]);
    refused(&out, "has no beacon");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_renamed_pseudo_reality_is_not_the_design_model_for_argos() {
    let dir = temp_dir("hostile-renamed");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let renamed = with_line(&builtin("models", "pseudo-reality"), "name", "name = \"design\"");
    let model = write(&dir, "renamed.toml", &renamed);
    let out = gianduja(&[
        "evaluate",
        &controller,
        "--mission",
        "stop",
        "--model",
        &model,
        "--engine",
        "argos",
        "--runs",
        "1",
    ]);
    refused(&out, "the ARGoS3 engine runs the mission files' own model");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tracking file of `mission`'s 1200 steps with the robots on a line across the arena; robot 0
/// at `first` in step 1.
fn tracked_line(first: (f64, f64)) -> String {
    let mut csv = String::from("step,robot,x_m,y_m\n");
    for step in 1..=1200 {
        for robot in 0..20 {
            let (x, y) = if step == 1 && robot == 0 { first } else { (f64::from(robot) / 20.0 - 0.5, 0.0) };
            csv.push_str(&format!("{step},{robot},{x},{y}\n"));
        }
    }
    csv
}

#[test]
fn failed_commands_change_nothing_and_inputs_stay_what_they_were() {
    let dir = temp_dir("hostile-fourth");
    let d = |name: &str| dir.join(name).to_str().unwrap().to_string();
    // irace export checks every file before it writes one.
    let scenario = dir.join("scenario");
    std::fs::create_dir_all(scenario.join("target-runner")).unwrap();
    std::fs::write(scenario.join("parameters.txt"), "mine").unwrap();
    refused(
        &gianduja(&["irace", "export", "--method", "gianduja", "--mission", "stop", &d("scenario")]),
        "a directory",
    );
    assert_eq!(std::fs::read_to_string(scenario.join("parameters.txt")).unwrap(), "mine");
    // A tracked position far beyond the walls, and a run listed twice, are refused.
    let good = write(&dir, "good.csv", &tracked_line((-0.5, 0.0)));
    let away = write(&dir, "away.csv", &tracked_line((0.0, 5.0)));
    refused(&score_tracking(&away), "step 1, robot 0 is at (0, 5), beyond the arena's walls");
    succeeded(&score_tracking(&good));
    // --import-real: all rows are checked before any result is written.
    let root = fabricated_experiment(&dir, "real", &["design"]);
    // The budget an experiment may run (the fabricated results say 1000).
    let plan = root.join("plan.toml").to_str().unwrap().to_string();
    std::fs::write(&plan, std::fs::read_to_string(&plan).unwrap().replace("budget = 1000", "budget = 1400")).unwrap();
    for entry in std::fs::read_dir(root.join("designs")).unwrap() {
        let file = entry.unwrap().path().join("result.json");
        let text = std::fs::read_to_string(&file).unwrap().replace("\"budget\":1000", "\"budget\":1400");
        std::fs::write(&file, text).unwrap();
    }
    let result = root.join("designs/0000-stop-chocolate-0/result.json");
    let before = std::fs::read_to_string(&result).unwrap();
    let real = dir.join("real");
    std::fs::create_dir_all(&real).unwrap();
    std::fs::copy(&good, real.join("good.csv")).unwrap();
    // Another run (its text differs), a hard link to the first and a copy of it.
    std::fs::write(real.join("again.csv"), format!("# another run\n{}", std::fs::read_to_string(&good).unwrap()))
        .unwrap();
    std::fs::hard_link(real.join("good.csv"), real.join("linked.csv")).unwrap();
    std::fs::copy(&good, real.join("copied.csv")).unwrap();
    let import_real = |rows: &str| {
        std::fs::write(real.join("runs.csv"), format!("design,file,case,beacon_start_step\n{rows}")).unwrap();
        gianduja(&["experiment", &plan, "-o", root.to_str().unwrap(), "--import-real", real.to_str().unwrap()])
    };
    let second = root.join("designs/0001-stop-chocolate-1/result.json");
    let second_text = std::fs::read_to_string(&second).unwrap();
    std::fs::remove_file(&second).unwrap();
    refused(&import_real("0,good.csv,,\n1,again.csv,,\n"), "design 1 has no result yet");
    assert_eq!(std::fs::read_to_string(&result).unwrap(), before, "design 0's result was changed");
    refused(&import_real("0,good.csv,,\n0,good.csv,,\n"), "the tracked run good.csv is listed twice");
    refused(&import_real("0,good.csv,,\n1,./good.csv,,\n"), "the tracked run ./good.csv is listed twice");
    // Found by the ninth probe: a hard link was imported as a second run.
    refused(&import_real("0,good.csv,,\n0,linked.csv,,\n"), "the tracked run linked.csv is listed twice");
    refused(&import_real("0,good.csv,,\n0,copied.csv,,\n"), "hold the same run (one file, or a copy of it)");
    // The header first (without it the first run was taken for it, and dropped), then runs.
    for (manifest, needle) in [
        ("0,good.csv,,\n", "line 1: expected the header `design,file,case,beacon_start_step`, found `0,good.csv,,`"),
        ("# no runs yet\n", "no runs listed"),
        ("\u{feff}design,file,case,beacon_start_step\n", "no runs listed after the header"),
    ] {
        std::fs::write(real.join("runs.csv"), manifest).unwrap();
        let out =
            gianduja(&["experiment", &plan, "-o", root.to_str().unwrap(), "--import-real", real.to_str().unwrap()]);
        refused(&out, needle);
    }
    // A report whose page cannot be written writes none of its files.
    std::fs::write(&second, second_text).unwrap();
    std::fs::create_dir(root.join("report.html")).unwrap();
    refused(&gianduja(&["report", root.to_str().unwrap()]), "report.html");
    assert!(!root.join("report.md").exists() && !root.join("results.csv").exists());
    // A model named `real` would pass simulated runs off as the robots'.
    let named_real = write(
        &dir,
        "real-plan.toml",
        &with_line(&std::fs::read_to_string(&plan).unwrap(), "models", "models = [\"design\", \"real\"]"),
    );
    refused(&gianduja(&["experiment", &named_real, "-o", &d("named-real")]), "reserved for the real robots");
    // One mission or model under two names: a built-in and a copy of its file, two paths to
    // one file.
    let plan_text = std::fs::read_to_string(&plan).unwrap();
    let copy = write(&dir, "stop-copy.toml", &builtin("missions", "stop"));
    let dotted = format!("{}/./stop-copy.toml", dir.display());
    for (field, line, needle) in [
        ("missions", format!("missions = [\"stop\", \"{copy}\"]"), "one mission twice: `stop` and"),
        ("missions", format!("missions = [\"{copy}\", \"{dotted}\"]"), "are the same mission"),
        (
            "models",
            format!("models = [\"design\", \"{}\"]", write(&dir, "d.toml", &builtin("models", "design"))),
            "one model twice: `design` and",
        ),
    ] {
        let twice = write(&dir, "twice-plan.toml", &with_line(&plan_text, field, &line));
        refused(&gianduja(&["experiment", &twice, "-o", &d("twice")]), needle);
    }
    edited_missions_and_locked_designs_are_refused(&dir);
    contradicting_and_ignored_options_are_refused(&dir, &plan);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Options that contradict a file or would be ignored (part of
/// [`failed_commands_change_nothing_and_inputs_stay_what_they_were`]; `plan` an experiment's).
fn contradicting_and_ignored_options_are_refused(dir: &Path, plan: &str) {
    // A method given for a file that names another; settings given with --resume.
    let chocolate = write(dir, "c.automode", "# method: chocolate\n--nstates 1 --s0 0 --rwm0 5\n");
    refused(&gianduja(&["controller", "show", "--method", "gianduja", &chocolate]), "holds a chocolate controller");
    refused(&run(&runtime_bin(), &["verify", &chocolate, "--method", "gianduja"]), "holds a chocolate controller");
    refused(
        &gianduja(&["design", "--resume", dir.join("none.checkpoint").to_str().unwrap(), "--seed", "9"]),
        "cannot be used with '--seed",
    );
    // Options that would be ignored: a run to trace without a trace, a schedule for one design.
    refused(&gianduja(&["evaluate", &chocolate, "--mission", "stop", "--trace-run", "1"]), "--trace");
    refused(
        &gianduja(&["experiment", plan, "-o", dir.join("sched").to_str().unwrap(), "--robot-schedule", "--only", "0"]),
        "--only",
    );
    // A thread count `bench` would measure twice, or a count of none.
    refused(&gianduja(&["bench", "--threads", "1,1", "--runs", "1"]), "--threads names 1 twice");
    refused(&gianduja(&["bench", "--threads", "0"]), "from 1 to 4096");
}

/// A mission file edited between two runs of an experiment, and a cluster task whose one design
/// another host has locked (part of [`failed_commands_change_nothing_and_inputs_stay_what_they_were`]).
fn edited_missions_and_locked_designs_are_refused(dir: &Path) {
    let short_stop = with_line(&builtin("missions", "stop"), "duration_s", "duration_s = 5");
    let mission = write(dir, "m.toml", &short_stop);
    let edited_plan = write(
        dir,
        "m-plan.toml",
        &format!(
            "methods = [\"gianduja\"]\nmissions = [{mission:?}]\ndesigns = 2\nbudget = 1400\nseed = 1\nmodels = [\"design\"]\n"
        ),
    );
    let experiment = |extra: &[&str]| {
        let mut args = vec![
            "experiment",
            edited_plan.as_str(),
            "-o",
            dir.join("edited").to_str().unwrap().to_owned().leak(),
            "--threads",
            "1",
        ];
        args.extend_from_slice(extra);
        gianduja(&args)
    };
    succeeded(&experiment(&["--only", "0"]));
    std::fs::write(&mission, with_line(&short_stop, "robots", "robots = 4")).unwrap();
    refused(&experiment(&[]), "is not the file this experiment began with");
    assert!(!dir.join("edited/designs/0001-m-gianduja-1/result.json").exists());
    // The record emptied: nothing left to check the mission against (found by the sixth probe).
    std::fs::write(&mission, &short_stop).unwrap();
    let inputs = dir.join("edited/inputs.toml");
    let record = std::fs::read_to_string(&inputs).unwrap();
    std::fs::write(&inputs, "").unwrap();
    refused(&experiment(&[]), "does not record");
    // The record removed, once designs have begun (found by the ninth probe).
    std::fs::remove_file(&inputs).unwrap();
    refused(&experiment(&[]), "inputs.toml is missing, but designs have begun");
    assert!(!inputs.exists());
    // A record of a file there that the plan does not read was "not there" (the seventeenth probe).
    std::fs::write(&inputs, format!("{record}{:?} = \"1 bytes, crc32 00000000\"\n", edited_plan)).unwrap();
    refused(&experiment(&[]), "a file the plan does not read: the record or the plan was edited");
    std::fs::write(&inputs, record).unwrap();
    // A cluster task whose one design is locked by another host fails.
    std::fs::write(&mission, &short_stop).unwrap();
    let lock_dir = dir.join("edited/designs/0001-m-gianduja-1");
    std::fs::create_dir_all(&lock_dir).unwrap();
    std::fs::write(lock_dir.join("lock"), "12 some-other-host\n").unwrap();
    refused(&experiment(&["--only", "1"]), "is being run by");
}

#[test]
fn a_robot_that_leaves_before_the_run_frees_its_place() {
    let dir = temp_dir("hostile-left");
    let mission = write(
        &dir,
        "two.toml",
        &with_line(&with_line(&builtin("missions", "stop"), "robots", "robots = 2"), "duration_s", "duration_s = 1"),
    );
    let (server, port) = serve(&["--mission", &mission, "--join-timeout", "20"]);
    // Robot 0 joins and leaves at once.
    let (gone, reply) = hello(port);
    assert!(matches!(reply, ServerMessage::Welcome { robot_id: 0, .. }), "{reply:?}");
    drop(gone);
    std::thread::sleep(Duration::from_millis(100));
    // Two runtimes then take both places and the run ends with a score.
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let backend = format!("sim=127.0.0.1:{port}");
    let robots: Vec<Child> = (0..2)
        .map(|_| {
            Command::new(runtime_bin())
                .args(["run", &controller, "--backend", &backend])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let out = wait_limited(server, LIMIT, "sim-serve");
    for robot in robots {
        assert!(wait_limited(robot, LIMIT, "epuck-runtime").status.success());
    }
    let e = stderr(&out);
    assert!(out.status.success() && e.contains("robot 0 left before the run began"), "{e}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("score "), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Whether `bytes` hold an ESC or BEL byte: text that would act on a terminal.
fn acts_on_a_terminal(bytes: &[u8]) -> bool {
    bytes.iter().any(|&b| b == 0x1b || b == 0x07)
}

#[test]
fn input_text_reaches_the_terminal_printable_and_hints_are_quoted() {
    let dir = temp_dir("hostile-terminal");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // An input file's text quoted in an error: its escape sequences shown, not sent.
    let mission = write(&dir, "esc.toml", "name = \"x\"\n\u{1b}]0;PWNED\u{7} = = \n");
    let out = evaluate(&controller, &mission, "design");
    refused(&out, "esc.toml");
    assert!(!acts_on_a_terminal(&out.stderr) && stderr(&out).contains("\\u{1b}]0;PWNED\\u{7}"), "{}", stderr(&out));
    let tracking = write(&dir, "esc.csv", "step\u{1b}[2J,robot\n");
    let out = score_tracking(&tracking);
    refused(&out, "found `step\\u{1b}[2J,robot`");
    assert!(!acts_on_a_terminal(&out.stderr), "{}", stderr(&out));
    // A plan's name is the report's title: no control characters.
    let plan = write(
        &dir,
        "p.toml",
        "name = \"a\\u001b[2Jb\"\nmethods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 1\nbudget = 1400\nseed = 1\n",
    );
    let out = gianduja(&["experiment", &plan, "-o", dir.join("ex").to_str().unwrap()]);
    refused(&out, "the plan's name \"a\\u{1b}[2Jb\" holds the control character");
    assert!(!acts_on_a_terminal(&out.stderr));
    // Nor its missions and models, which name directories, figures and report rows (twenty-second
    // probe): a mission file named with an ESC, refused before anything is made.
    let copy = dir.join("e\u{1b}[31mred.toml");
    std::fs::copy(&mission, &copy).unwrap();
    let plan = write(
        &dir,
        "p2.toml",
        &format!(
            "methods = [\"gianduja\"]\nmissions = [\"{}/e\\u001b[31mred.toml\"]\ndesigns = 1\nbudget = 1400\nseed = 1\n",
            dir.display()
        ),
    );
    let out = gianduja(&["experiment", &plan, "-o", dir.join("ex2").to_str().unwrap()]);
    refused(&out, "e\\u{1b}[31mred.toml\", which holds the control character");
    assert!(!acts_on_a_terminal(&out.stderr) && !dir.join("ex2").exists());
    // A plan's counts are said with one range, whatever is wrong with them.
    for designs in ["0", "-1", "4294967297", "100001"] {
        let plan = write(
            &dir,
            "p3.toml",
            &format!("methods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = {designs}\nbudget = 1400\nseed = 1\n"),
        );
        let out = gianduja(&["experiment", &plan, "-o", dir.join("ex3").to_str().unwrap()]);
        refused(&out, &format!("{designs}: expected a whole number from 1 to 100000"));
    }
    // So are its budget's (found by the thirteenth session's review: "from 0 to
    // 18446744073709551615", and a float's type for `1e20`).
    for (budget, said) in [("-1", "-1"), ("0", "0"), ("1e20", "1e20"), ("2.5", "2.5"), ("1000000001", "1000000001")] {
        let plan = write(
            &dir,
            "p4.toml",
            &format!("methods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 1\nbudget = {budget}\nseed = 1\n"),
        );
        let out = gianduja(&["experiment", &plan, "-o", dir.join("ex4").to_str().unwrap()]);
        refused(&out, &format!("{said}: expected a whole number from 1 to 1000000000"));
    }
    // Hints to copy into a shell quote what the shell would act on.
    let trace = dir.join("run.jsonl");
    let args = ["evaluate", &controller, "--mission", "stop", "--runs", "1", "--trace", trace.to_str().unwrap()];
    succeeded(&gianduja(&args));
    let frames = dir.join("q'b $(id)");
    let out = gianduja(&["replay", "--frames", frames.to_str().unwrap(), "--every", "600", trace.to_str().unwrap()]);
    succeeded(&out);
    let said = String::from_utf8_lossy(&out.stdout).to_string();
    let quoted = format!("-i '{}/q'\\''b $(id)/frame-*.png' run.mp4", dir.display());
    assert!(said.contains(&quoted), "{said}");
    // irace stops at once on a budget below its minimum: so do we, before writing.
    let scenario = dir.join("scenario");
    let out = irace_export("stop", &["--budget", "1"], &scenario);
    refused(&out, "budget 1 is too small: irace needs at least");
    assert!(!scenario.join("scenario.txt").exists());
    // A Graphviz that fails is not "not installed"; asked for by name, its failure is an error.
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::write(bin.join("dot"), "#!/bin/sh\nexit 3\n").unwrap();
    std::fs::set_permissions(bin.join("dot"), std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let svg = dir.join("c.svg");
    let show = |renderer: &str| {
        let args = ["controller", "show", "--svg", svg.to_str().unwrap(), "--renderer", renderer, &controller];
        let mut command = Command::new(gianduja_bin());
        command.args(args).env("PATH", &path).stdout(Stdio::piped()).stderr(Stdio::piped());
        wait_limited(command.spawn().unwrap(), Duration::from_secs(60), "controller show")
    };
    let out = show("auto");
    succeeded(&out);
    assert!(stderr(&out).contains("Graphviz's `dot -V` failed"), "{}", stderr(&out));
    refused(&show("graphviz"), "Graphviz's `dot` failed (exit status: 3)");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn options_a_command_would_ignore_are_refused() {
    let dir = temp_dir("hostile-ignored");
    let plan = write(
        &dir,
        "p.toml",
        "methods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 1\nbudget = 1400\nseed = 1\n",
    );
    let out = dir.join("ex");
    for extra in [&["--only", "0"][..], &["--mpi"][..]] {
        let mut args = vec!["experiment", plan.as_str(), "-o", out.to_str().unwrap(), "--slurm"];
        args.extend_from_slice(extra);
        let ran = gianduja(&args);
        assert_eq!(ran.status.code(), Some(2), "{args:?}: {}", stderr(&ran));
        assert!(stderr(&ran).contains("cannot be used with"), "{}", stderr(&ran));
    }
    assert!(!out.join("slurm").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `gianduja args` with its standard output on `/dev/full` (a full disk), within [`LIMIT`].
fn gianduja_to_full_disk(args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let child = Command::new(gianduja_bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(full)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_limited(child, LIMIT, &format!("gianduja {} > /dev/full", args.join(" ")))
}

#[test]
fn the_eighth_probe_stdout_logs_locks_and_marks() {
    let dir = temp_dir("hostile-eighth");
    let controller = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/golden/chocolate-v1.gfsm");
    let controller = controller.to_str().unwrap();
    // A standard output that cannot be written was a panic (status 101); help was status 0.
    for args in [
        vec!["controller", "show", controller],
        vec!["evaluate", controller, "--mission", "stop", "--runs", "1", "--threads", "1"],
        vec!["--help"],
    ] {
        refused(&gianduja_to_full_disk(&args), "cannot write to standard output: No space left on device");
    }
    // A reader gone (`| head`) ends a command quietly with 141, as SIGPIPE would, help included.
    for args in [vec!["--help"], vec!["controller", "show", controller]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let child = Command::new(gianduja_bin())
            .args(&args)
            .stdin(Stdio::null())
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = wait_limited(child, LIMIT, &args.join(" "));
        assert_eq!(out.status.code(), Some(141), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).is_empty(), "{args:?}: {}", stderr(&out));
    }
    // A design log that cannot be written was given up without a word.
    let out = dir.join("logged.gfsm");
    let logged = gianduja(&[
        "design",
        "--mission",
        "stop",
        "--method",
        "chocolate",
        "--optimizer",
        "random",
        "--budget",
        "20",
        "--threads",
        "1",
        "-o",
        out.to_str().unwrap(),
        "--log",
        "/dev/full",
    ]);
    succeeded(&logged);
    assert!(stderr(&logged).contains("the design log /dev/full could not be written"), "{}", stderr(&logged));
    // Two designs of one output ran at once, over each other's checkpoint and log.
    let held = dir.join("held.gfsm");
    let host = designer::process::this_host();
    std::fs::write(dir.join("held.gfsm.lock"), format!("{} {host}\n", std::process::id())).unwrap();
    let design = ["design", "--mission", "stop", "--method", "chocolate", "--budget", "1350", "--threads", "1", "-o"];
    let mut args = design.to_vec();
    args.push(held.to_str().unwrap());
    refused(&gianduja(&args), "is being run by process");
    assert!(!held.exists() && !dir.join("held.gfsm.log").exists(), "the refused design wrote something");
    // A start area robots fill only on most seeds failed late, naming no run.
    let cramped = builtin("missions", "stop");
    let cramped = with_line(&with_line(&cramped, "x_m", "x_m = [0.0, 0.37]"), "y_m", "y_m = [0.0, 0.37]");
    let cramped = write(&dir, "cramped.toml", &cramped);
    let out = gianduja(&["evaluate", controller, "--mission", &cramped, "--runs", "10", "--threads", "1"]);
    refused(&out, "run seed 17027085370592858547: cannot place robot 19");
    assert_eq!(
        stderr(&out).matches("cover 40% of the start area: placing them may fail").count(),
        1,
        "{}",
        stderr(&out)
    );
    // A tracking file naming robot 255 on every step grew a table by 256 robots a step: 1.2 GB
    // for this 3 MB file, before its error. Under an 800 MB limit of address space it must give
    // the error, not fail to allocate.
    let mut amplified = String::from("step,robot,x_m,y_m\n");
    (1..=200_000).for_each(|s| amplified.push_str(&format!("{s},255,0,0\n")));
    let amplified = write(&dir, "amplified.csv", &amplified);
    let bin = gianduja_bin();
    let limited = ["-c", "ulimit -v 800000 && exec \"$0\" \"$@\"", bin.to_str().unwrap(), "score-tracking"];
    let out = run(Path::new("/bin/sh"), &[&limited[..], &[&amplified, "--mission", "stop"]].concat());
    refused(&out, "step 1 does not list robot 0");
    // A byte-order mark hid an `.automode` file's method line.
    let marked = write(&dir, "marked.automode", "\u{feff}# method: chocolate\r\n--nstates 1 --s0 1\r\n");
    let shown = gianduja(&["controller", "show", &marked]);
    succeeded(&shown);
    assert!(!stderr(&shown).contains('\u{feff}'), "{}", stderr(&shown));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_eighth_probes_leftovers() {
    let dir = temp_dir("hostile-eighth-left");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // A trace of a 100,000 s mission was built in memory, gigabytes of it, before being written.
    let long = with_line(&builtin("missions", "stop"), "duration_s", "duration_s = 100000");
    let long = write(&dir, "long.toml", &long);
    let trace = dir.join("long.trace");
    let out =
        gianduja(&["evaluate", &controller, "--mission", &long, "--runs", "1", "--trace", trace.to_str().unwrap()]);
    refused(&out, "would hold 20000000 poses (20 bodies × 1000000 steps)");
    assert!(!trace.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `gianduja args` from the directory `cwd`, within [`LIMIT`].
fn gianduja_in(cwd: &Path, args: &[&str]) -> Output {
    run_in(&gianduja_bin(), cwd, args)
}

/// Runs `program args` from the directory `cwd`, with stdin closed, within [`LIMIT`].
fn run_in(program: &Path, cwd: &Path, args: &[&str]) -> Output {
    let child = Command::new(program)
        .current_dir(cwd)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_limited(child, LIMIT, &args.join(" "))
}

#[test]
fn the_ninth_probe_plans_reports_and_links() {
    let dir = temp_dir("hostile-ninth");
    // A plan beside its mission file, run from elsewhere: its path is read from where the
    // command runs, which the error now says; the Slurm scripts run from where the experiment
    // began, so that submit.sh may be run from anywhere.
    let plans = dir.join("pf");
    std::fs::create_dir_all(&plans).unwrap();
    let short_stop = with_line(&builtin("missions", "stop"), "duration_s", "duration_s = 5");
    write(&plans, "m.toml", &short_stop);
    let plan = "methods = [\"chocolate\"]\nmissions = [\"m.toml\"]\ndesigns = 1\nbudget = 1350\nseed = 7\nevaluations = 2\nmodels = [\"design\"]\n";
    write(&plans, "plan.toml", plan);
    let out = gianduja_in(&dir, &["experiment", "pf/plan.toml", "-o", "e", "--slurm"]);
    refused(&out, "m.toml: no such file in the directory you run in");
    succeeded(&gianduja_in(&plans, &["experiment", "plan.toml", "-o", "../e", "--slurm"]));
    let elsewhere = dir.join("other");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let task = Command::new("bash")
        .current_dir(&elsewhere)
        .arg(dir.join("e/slurm/designs.sh"))
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("SLURM_CPUS_PER_TASK", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    succeeded(&wait_limited(task, LIMIT, "designs.sh"));
    assert!(dir.join("e/designs/0000-m-chocolate-0/result.json").exists());
    // The record of the experiment's inputs removed: refused as an emptied one is (in
    // `edited_missions_and_locked_designs_are_refused`).
    let record = std::fs::read(dir.join("e/inputs.toml")).unwrap();
    std::fs::remove_file(dir.join("e/inputs.toml")).unwrap();
    let out = gianduja_in(&plans, &["experiment", "plan.toml", "-o", "../e"]);
    refused(&out, "inputs.toml is missing, but designs have begun");
    // The way on for an experiment begun before the record existed: record the files anew.
    succeeded(&gianduja_in(&plans, &["experiment", "plan.toml", "-o", "../e", "--record-inputs"]));
    assert_eq!(std::fs::read(dir.join("e/inputs.toml")).unwrap(), record);
    // A finished design's directory renamed by hand: refused before the design is run again.
    let design = dir.join("e/designs/0000-m-chocolate-0");
    std::fs::rename(&design, design.with_extension("bak")).unwrap();
    let out = gianduja_in(&plans, &["experiment", "plan.toml", "-o", "../e"]);
    refused(&out, "holds the result of design 0, whose directory is");
    assert!(!design.exists(), "not run again");
    // A mission file of a long name: its design directories' names would be too long for the
    // file system ("File name too long", naming nothing), and the Slurm scripts were written.
    let long = format!("{}.toml", "m".repeat(240));
    write(&plans, &long, &short_stop);
    write(&plans, "long-plan.toml", &plan.replace("m.toml", &long));
    for extra in [&[][..], &["--slurm"]] {
        let mut args = vec!["experiment", "long-plan.toml", "-o", "../long"];
        args.extend_from_slice(extra);
        refused(&gianduja_in(&plans, &args), "more than a file system allows (255): give its file a shorter name");
    }
    assert!(!dir.join("long").exists());
    // With JSON diagnostics, the error that ends the run is a JSON object too.
    let out = gianduja(&["--log-format", "json", "evaluate", "--mission", "stop", "nosuch.gfsm"]);
    refused(&out, "nosuch.gfsm");
    let line: serde_json::Value = serde_json::from_str(stderr(&out).trim()).expect("one JSON object");
    assert_eq!(line["level"], "ERROR", "{line}");
    assert!(line["fields"]["message"].as_str().unwrap().contains("cannot read controller nosuch.gfsm"), "{line}");
    // `bench`: a mission named twice was timed twice, `--rounds` alone ignored, a cause said twice.
    refused(&gianduja(&["bench", "--mission", "stop", "--mission", "stop"]), "names one mission twice");
    refused(&gianduja(&["bench", "--rounds", "5"]), "--compare");
    let out = gianduja(&["bench", "--compare", dir.to_str().unwrap(), "--runs", "1", "--mission", "stop"]);
    // (a directory: said so since the twenty-first probe, where it was "Permission denied").
    refused(&out, "is a directory: give the older `gianduja` binary itself");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An ARGoS3 configuration in `dir` whose `automode_main` scores every run 1, with STOP's
/// mission file: its path.
fn fake_argos(dir: &Path) -> String {
    let missions = dir.join("missions");
    std::fs::create_dir_all(&missions).unwrap();
    std::fs::write(missions.join("stop.argos"), "<argos-configuration/>\n").unwrap();
    let runner = write(dir, "am.sh", "#!/bin/sh\necho 'Score 1'\n");
    Command::new("chmod").args(["+x", &runner]).status().unwrap();
    write(dir, "argos.toml", "automode_main = \"am.sh\"\nmissions = \"missions\"\n")
}

#[test]
fn the_tenth_probe_links_fifos_and_names() {
    use std::os::unix::fs::symlink;
    let dir = temp_dir("hostile-tenth");
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 0 --rwm0 5");
    // An output that is a symbolic link stays one: the file it leads to is replaced...
    let (link, target) = (dir.join("out.svg"), dir.join("real.svg"));
    symlink(&target, &link).unwrap();
    succeeded(&gianduja(&["controller", "show", "--svg", link.to_str().unwrap(), &controller]));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
    assert!(std::fs::read_to_string(&target).unwrap().contains("<svg"));
    // ...and one to standard output is written through it, in order with what else is printed
    // there (the trace, then the scores' CSV).
    let fd_link = dir.join("stdout.jsonl");
    symlink("/proc/self/fd/1", &fd_link).unwrap();
    for trace in [fd_link.to_str().unwrap(), "/dev/stdout"] {
        let out = gianduja(&["evaluate", &controller, "--mission", "stop", "--runs", "1", "--trace", trace]);
        succeeded(&out);
        // The table after the trace (a JSON or CSV report must have the standard output to itself).
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.starts_with("{\"format\":\"gianduja-trace\"") && text.contains("\n  run    0  score "), "{trace}");
    }
    assert!(std::fs::symlink_metadata(&fd_link).unwrap().file_type().is_symlink());
    assert!(std::fs::symlink_metadata("/dev/stdout").unwrap().file_type().is_symlink());
    // A design into a FIFO waited for a reader, deaf to signals; a device as its checkpoint was
    // "already there"; a file name that is not UTF-8 failed after the first checkpoint.
    let fifo = dir.join("log.fifo");
    mkfifo(&fifo);
    let output = dir.join("d.gfsm");
    let design = |extra: &[&std::ffi::OsStr]| {
        let mut command = Command::new(gianduja_bin());
        command.args(["design", "--mission", "stop", "--method", "chocolate", "--budget", "1350", "-o"]);
        command.arg(&output).args(extra).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
        wait_limited(command.spawn().unwrap(), LIMIT, "design")
    };
    refused(&design(&["--log".as_ref(), fifo.as_os_str()]), "is a FIFO that no process reads");
    // One with a reader gets the log, as a pipe does.
    let reader = drain(&fifo);
    std::thread::sleep(Duration::from_millis(100));
    succeeded(&design(&["--log".as_ref(), fifo.as_os_str()]));
    assert!(String::from_utf8_lossy(&drained(&fifo, reader)).contains("\"iteration\":1"), "the log's lines");
    std::fs::remove_file(&output).unwrap();
    let fifo_output = dir.join("out.fifo");
    mkfifo(&fifo_output);
    refused(&design(&["--checkpoint".as_ref(), fifo_output.as_os_str()]), "is not a regular file (a FIFO or a device)");
    refused(
        &design(&["--checkpoint".as_ref(), "/dev/null".as_ref()]),
        "the checkpoint /dev/null is not a regular file",
    );
    use std::os::unix::ffi::OsStrExt;
    let odd = dir.join(std::ffi::OsStr::from_bytes(b"bad\xff.log"));
    refused(&design(&["--log".as_ref(), odd.as_os_str()]), "a design's file names must be UTF-8");
    assert!(!designer::lock::lock_of(&output).exists() && !output.exists());
    // ARGoS3 ran its own STOP for an edited copy of it that kept the name.
    let config = fake_argos(&dir);
    let edited = write(&dir, "s5.toml", &with_line(&builtin("missions", "stop"), "robots", "robots = 5"));
    let out =
        gianduja(&["evaluate", &controller, "--mission", &edited, "--engine", "argos", "--argos-config", &config]);
    refused(&out, "this file is named `stop` but is not that mission");
    // Control characters in a file's name reach the terminal shown, not raw.
    let marked = dir.join("x\u{1b}[31mRED\nl2.gfsm");
    std::fs::copy(&controller, &marked).unwrap();
    let out = gianduja(&["evaluate", "--mission", "stop", "--runs", "1", marked.to_str().unwrap()]);
    succeeded(&out);
    assert!(!String::from_utf8_lossy(&out.stdout).contains('\u{1b}'));
    for command in ["verify", "inspect"] {
        let out = run(&runtime_bin(), &[command, marked.to_str().unwrap()]);
        succeeded(&out);
        assert!(!String::from_utf8_lossy(&out.stdout).contains('\u{1b}'), "{command}");
    }
    // With JSON diagnostics, the progress lines are JSON objects too.
    let out = short_design(&output, &["--log-format", "json"], &[]);
    succeeded(&out);
    for line in stderr(&out).lines() {
        assert!(serde_json::from_str::<serde_json::Value>(line).is_ok(), "not JSON: {line}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_tenth_probes_fixes_reviewed() {
    let dir = temp_dir("hostile-tenth-reviewed");
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 0 --rwm0 5");
    // A trace to /dev/stdout while standard output is a file: written through the process's own
    // descriptor, so the table printed after it follows it instead of writing over its start.
    let captured = dir.join("captured.txt");
    let mut command = Command::new(gianduja_bin());
    command.args(["evaluate", &controller, "--mission", "stop", "--runs", "1"]);
    command.args(["--trace", "/dev/stdout"]).stdin(Stdio::null()).stderr(Stdio::piped());
    command.stdout(std::fs::File::create(&captured).unwrap());
    succeeded(&wait_limited(command.spawn().unwrap(), LIMIT, "evaluate --trace /dev/stdout"));
    let text = std::fs::read_to_string(&captured).unwrap();
    assert!(text.starts_with("{\"format\":\"gianduja-trace\"") && text.contains("\n  run    0  score "), "{text:.200}");
    // The log may go to standard error when that is a pipe (`2>&1 | tee`): a pipe has a reader.
    let output = dir.join("d.gfsm");
    let out = short_design(&output, &[], &["--log", "/dev/stderr"]);
    succeeded(&out);
    assert!(stderr(&out).contains("\"iteration\""), "the log went to stderr: {}", stderr(&out));
    // Progress lines stay under -q with JSON diagnostics, as they do in text.
    std::fs::remove_file(&output).unwrap();
    let out = short_design(&output, &["--log-format", "json", "-q"], &[]);
    succeeded(&out);
    assert!(stderr(&out).lines().any(|l| l.contains("\"progress\":true")), "{}", stderr(&out));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `gianduja` with `env` set (and `PATH` put first with `path_first`).
fn gianduja_with(env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut command = Command::new(gianduja_bin());
    command.args(args).envs(env.iter().copied()).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    wait_limited(command.spawn().unwrap(), LIMIT, &args.join(" "))
}

#[test]
fn the_tenth_probes_leftovers_fifos_frames_and_argos() {
    use std::os::unix::fs::symlink;
    let dir = temp_dir("hostile-tenth-left");
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 0 --rwm0 5");
    // A FIFO no process reads held `show --svg` and `evaluate --trace` until a signal.
    let (picture, fifo) = (dir.join("nobody.svg"), dir.join("nobody.jsonl"));
    mkfifo(&picture);
    mkfifo(&fifo);
    let (picture, fifo) = (picture.to_str().unwrap(), fifo.to_str().unwrap());
    refused(&gianduja(&["controller", "show", "--svg", picture, &controller]), "is a FIFO that no process reads");
    refused(
        &gianduja(&["evaluate", &controller, "--mission", "stop", "--runs", "1", "--trace", fifo]),
        "is a FIFO that no process reads",
    );
    // `replay --frames` onto a file said "File exists".
    let trace = dir.join("t.jsonl");
    let out =
        gianduja(&["evaluate", &controller, "--mission", "stop", "--runs", "1", "--trace", trace.to_str().unwrap()]);
    succeeded(&out);
    let file = write(&dir, "frames.txt", "mine\n");
    let out = gianduja(&["replay", trace.to_str().unwrap(), "--frames", &file]);
    refused(&out, "--frames");
    assert!(stderr(&out).contains("not a directory"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine\n");
    // A `dot` that succeeds without a picture left an empty SVG.
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let dot = write(&bin, "dot", "#!/bin/sh\n[ \"$1\" = -V ] && echo 'dot - graphviz version 9' >&2\nexit 0\n");
    Command::new("chmod").args(["+x", &dot]).status().unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let svg = dir.join("c.svg");
    let out = gianduja_with(&[("PATH", &path)], &["controller", "show", "--svg", svg.to_str().unwrap(), &controller]);
    refused(&out, "wrote no SVG");
    assert!(!svg.exists());
    // ARGoS3: a copy of a built-in mission that differs only in a comment is that mission; a
    // TMPDIR that does not exist is not created; an empty GIANDUJA_ARGOS is no setting.
    let config = fake_argos(&dir);
    let commented = write(&dir, "s.toml", &format!("# my copy\n{}", builtin("missions", "stop")));
    let argos = ["evaluate", &controller, "--engine", "argos", "--argos-config", &config, "--runs", "1", "--mission"];
    succeeded(&gianduja(&[&argos[..], &[commented.as_str()]].concat()));
    let missing = dir.join("no-such-tmp");
    let out = gianduja_with(&[("TMPDIR", missing.to_str().unwrap())], &[&argos[..], &["stop"]].concat());
    refused(&out, "(TMPDIR) is not a directory");
    assert!(!missing.exists(), "TMPDIR was created");
    let home = dir.display().to_string();
    let out = gianduja_with(
        &[("GIANDUJA_ARGOS", ""), ("HOME", &home)],
        &["evaluate", &controller, "--engine", "argos", "--runs", "1", "--mission", "stop"],
    );
    refused(&out, &format!("no ARGoS3 configuration at {home}/.config/gianduja/argos.toml"));
    // A direction override in a file name is shown, not sent (it reversed what was read).
    let reversed = dir.join("x\u{202e}mfsg.exe.gfsm");
    std::fs::copy(&controller, &reversed).unwrap();
    let out = run(&runtime_bin(), &["verify", reversed.to_str().unwrap()]);
    succeeded(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("x\\u{202e}mfsg"), "{out:?}");
    // ...and so are the paths of the robot's own errors (its serial port here), and a FIFO as
    // its step log, which held the robot, deaf to SIGTERM, until someone read it, is refused.
    let port = dir.join("tty\u{1b}[2J");
    let out = run(
        &runtime_bin(),
        &["run", &controller, "--backend", "epuck", "--id", "3", "--serial", port.to_str().unwrap()],
    );
    refused(&out, "tty\\u{1b}[2J");
    assert!(!stderr(&out).contains('\u{1b}'));
    // Its usage errors, which echo the arguments, likewise.
    let out = run(&runtime_bin(), &["run", &controller, "--backend", "\u{1b}[31mX"]);
    refused(&out, "unknown backend `\\u{1b}[31mX`");
    assert!(!stderr(&out).contains('\u{1b}'));
    let steps = dir.join("steps.fifo");
    mkfifo(&steps);
    let out = run(&runtime_bin(), &["run", &controller, "--backend", "null", "--steps", steps.to_str().unwrap()]);
    refused(&out, "is a named FIFO: the robot would wait there for a reader");
    // Two links to one file are one output, and so is a dangling link to the coming controller.
    let output = dir.join("d.gfsm");
    let ahead = dir.join("ahead.checkpoint");
    symlink(&output, &ahead).unwrap();
    refused(&short_design(&output, &[], &["--checkpoint", ahead.to_str().unwrap()]), "are the same file");
    let (one, two) = (dir.join("one.gfsm"), dir.join("two.gfsm"));
    symlink(&output, &one).unwrap();
    symlink(&output, &two).unwrap();
    assert_eq!(designer::lock::lock_of(&one), designer::lock::lock_of(&two));
    assert_eq!(designer::lock::lock_of(&one), dir.join("d.gfsm.lock"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A fake `ssh` in `dir/NAME/` whose body is `body` (after `--` its next argument is the step's
/// script); the `PATH` that puts it first.
fn fake_ssh(dir: &Path, name: &str, body: &str) -> String {
    let bin = dir.join(name);
    std::fs::create_dir_all(&bin).unwrap();
    let ssh = write(
        &bin,
        "ssh",
        &format!("#!/bin/sh\nwhile [ $# -gt 0 ] && [ \"$1\" != \"--\" ]; do shift; done; shift\n{body}\n"),
    );
    Command::new("chmod").args(["+x", &ssh]).status().unwrap();
    format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default())
}

#[test]
fn the_eleventh_probe_robots_that_answer_nothing_forge_rows_or_hang() {
    let dir = temp_dir("hostile-eleventh-fleet");
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 1");
    let runtime = runtime_bin().display().to_string();
    // A robot whose ssh runs nothing and exits 0 (a forced command) was "installed" and "stopped".
    let silent = fake_ssh(&dir, "silent", "exit 0");
    for args in [
        &["flash", &controller, "--robot", "10.0.1.7", "--runtime", &runtime][..],
        &["swarm", "status", "--robot", "10.0.1.7"],
        &["swarm", "stop", "--robot", "10.0.1.7"],
    ] {
        let out = gianduja_with(&[("PATH", &silent)], args);
        refused(&out, "every robot failed");
        assert!(String::from_utf8_lossy(&out.stdout).contains("answered without running the step"), "{out:?}");
    }
    // A robot that is a local directory: its status file tried to add rows to the table.
    let (local, robots, robot_dir) = local_robot(&dir);
    let with_local = [("PATH", local.as_str())];
    succeeded(&gianduja_with(&with_local, &["flash", &controller, "--robots", &robots, "--runtime", &runtime]));
    let forged = "pid = 1\nstate = \"stopped\"\npfsm_state = \"1\\nepuck02  FAILED: forged\\u202e\"\n";
    write(&robot_dir, "status.toml", forged);
    let out = gianduja_with(&with_local, &["swarm", "status", "--robots", &robots]);
    succeeded(&out);
    let table = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(!table.lines().any(|l| l.starts_with("epuck02")) && !table.contains('\u{202e}'), "{table}");
    // A direction override in a host reached the table raw.
    refused(&gianduja(&["swarm", "status", "--robot", "h\u{202e}1"]), "direction overrides");
    // SIGTERM left the steps' ssh processes running.
    let pid_file = dir.join("ssh.pid");
    let hang = fake_ssh(&dir, "hang", &format!("echo $$ > {:?}; exec sleep 1000", pid_file));
    let mut command = Command::new(gianduja_bin());
    command.args(["swarm", "status", "--robot", "10.0.1.9"]).env("PATH", &hang);
    let child = command.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let started = Instant::now();
    while !pid_file.exists() && started.elapsed() < LIMIT {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(200));
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let out = wait_limited(child, LIMIT, "swarm status");
    refused(&out, "stopped by SIGTERM");
    assert_eq!(out.status.code(), Some(143), "128 + SIGTERM's 15");
    let ssh_pid = std::fs::read_to_string(&pid_file).unwrap().trim().to_string();
    let gone = || {
        !Path::new(&format!("/proc/{ssh_pid}")).exists()
            || std::fs::read_to_string(format!("/proc/{ssh_pid}/stat")).is_ok_and(|s| s.contains(") Z "))
    };
    let started = Instant::now();
    while !gone() && started.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(gone(), "the robot's ssh outlived gianduja");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A robot that is the directory `dir/robot`, reached by a fake ssh that runs each step here:
/// the `PATH` for it, the robots file, the robot's directory.
fn local_robot(dir: &Path) -> (String, String, PathBuf) {
    let local = fake_ssh(dir, "local", "exec sh -c \"$1\"");
    let robot_dir = dir.join("robot");
    let robots = format!(
        "[[robots]]\nname = \"epuck01\"\nhost = \"10.0.1.1\"\nbackend = \"null\"\ninstall_dir = {robot_dir:?}\n"
    );
    (local, write(dir, "robots.toml", &robots), robot_dir)
}

#[test]
fn the_eleventh_probe_robots_left_in_odd_states() {
    let dir = temp_dir("hostile-eleventh-states");
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 1");
    let runtime = runtime_bin().display().to_string();
    let (local, robots, robot_dir) = local_robot(&dir);
    let with_local = [("PATH", local.as_str())];
    let row = |out: &Output| String::from_utf8_lossy(&out.stdout).into_owned();
    succeeded(&gianduja_with(&with_local, &["flash", &controller, "--robots", &robots, "--runtime", &runtime]));
    // A rollback on a robot without the runtime blamed the previous controller.
    std::fs::copy(robot_dir.join("controller.gfsm"), robot_dir.join("controller.previous.gfsm")).unwrap();
    std::fs::remove_file(robot_dir.join("epuck-runtime")).unwrap();
    let out = gianduja_with(&with_local, &["flash", "--rollback", "--robots", &robots]);
    refused(&out, "every robot failed");
    assert!(row(&out).contains("no epuck-runtime installed"), "{out:?}");
    // A run over before the start loop saw it running was called FAILED.
    let finishing = "#!/bin/sh\nprintf 'pid = %s\\nstate = \"finished\"\\n' $$ > status.toml\n";
    let fake = write(&robot_dir, "epuck-runtime", finishing);
    Command::new("chmod").args(["+x", &fake]).status().unwrap();
    let out = gianduja_with(&with_local, &["swarm", "start", "--robots", &robots, "--in", "0", "--duration", "0.1"]);
    succeeded(&out);
    assert!(row(&out).contains("ran its whole duration already"), "{out:?}");
    // The steps' `set -e` held no more behind the end marker: a controller that could not be
    // kept as the previous one was "installed" into the directory in its place.
    std::fs::remove_file(robot_dir.join("controller.gfsm")).unwrap();
    std::fs::create_dir(robot_dir.join("controller.gfsm")).unwrap();
    let out = gianduja_with(&with_local, &["flash", &controller, "--robots", &robots, "--runtime", &runtime]);
    refused(&out, "every robot failed");
    assert!(std::fs::read_dir(robot_dir.join("controller.gfsm")).unwrap().next().is_none(), "moved into it");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_eleventh_probe_imports_and_irace() {
    let dir = temp_dir("hostile-eleventh-imports");
    // A warning on stderr became irace's cost: 0 for every configuration.
    let crowd = builtin("missions", "aggregation")
        .lines()
        .map(|l| match l {
            l if l.starts_with("x_m =") => "x_m = [0.3, 0.7]",
            l if l.starts_with("y_m =") => "y_m = [0.3, 0.7]",
            "name = \"aggregation\"" => "name = \"crowd\"",
            l => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let crowd = write(&dir, "crowd.toml", &crowd);
    let scenario = dir.join("ir");
    let export = ["irace", "export", "--method", "chocolate", "--mission", &crowd, "--budget", "1350"];
    succeeded(&gianduja(&[&export[..], &["--instances", "10", scenario.to_str().unwrap()]].concat()));
    let cost = Command::new(scenario.join("target-runner"))
        .current_dir(&scenario)
        .args(["1", "1", "1", "1234", "--nstates", "1", "--s0", "1"])
        .output()
        .unwrap();
    succeeded(&cost);
    let controller = import(&dir, "c", "chocolate", "--nstates 1 --s0 1");
    let direct =
        gianduja(&["evaluate", &controller, "--mission", &crowd, "--runs", "1", "--seed", "1234", "--format", "csv"]);
    assert!(stderr(&direct).contains("cover"), "the mission warns: {}", stderr(&direct));
    let score = String::from_utf8_lossy(&direct.stdout).lines().nth(1).unwrap().rsplit(',').next().unwrap().to_string();
    assert_eq!(String::from_utf8_lossy(&cost.stdout).trim(), format!("-{score}"));
    let left: Vec<_> = std::fs::read_dir(&scenario).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 5, "the runner's files are gone (the scenario and its record stay): {left:?}");
    // An import under another method than the file's `# method:` line dropped its parameters.
    let file = write(&dir, "g2e.automode", "# method: gianduja2-e\n--nstates 1 --s0 0 --rwm0 5 --brd0 0\n");
    let out =
        gianduja(&["controller", "import", "--method", "gianduja2", &file, "-o", dir.join("x.gfsm").to_str().unwrap()]);
    refused(&out, "the file holds a gianduja2-e controller (its `# method:` line), not a gianduja2 one");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_lying_simulator_is_not_believed() {
    let dir = temp_dir("hostile-lying");
    // A simulator that lies: a final score of NaN was printed as the run's, with success; a
    // line break in a refusal forged a log line of its own.
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    for (answers, needle) in [
        (
            vec![
                ServerMessage::Welcome { robot_id: 0, controller_seed: 1, steps: 1 },
                ServerMessage::Sense(hal::Readings::default()),
                ServerMessage::End { score: f64::NAN, failed: 0 },
            ],
            "a final score of NaN, which no mission gives",
        ),
        (vec![ServerMessage::Refused { reason: "full\nerror: spoof line".into() }], "full\\nerror: spoof line"),
    ] {
        let server = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let port = server.local_addr().unwrap().port();
        let lying = std::thread::spawn(move || {
            let (mut connection, _) = server.accept().unwrap();
            let _: ClientMessage = read_frame(&mut connection).unwrap();
            for answer in &answers {
                write_frame(&mut connection, answer).unwrap();
            }
            std::thread::sleep(Duration::from_millis(500));
        });
        let out = run(&runtime_bin(), &["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}")]);
        lying.join().unwrap();
        refused(&out, needle);
        assert!(!stderr(&out).lines().any(|l| l.starts_with("error: spoof")), "{}", stderr(&out));
    }
    // `irace export` of a method for a mission whose beacon its robots cannot hear, which
    // `design` refuses.
    let scenario = dir.join("irace");
    let out =
        gianduja(&["irace", "export", "--method", "chocolate", "--mission", "beacon-stop", scenario.to_str().unwrap()]);
    refused(&out, "which chocolate does not have");
    // In words, not a debug list ("(its bytes: [])"; found by the twenty-first probe).
    refused(&out, "does not have (it has none); methods that can:");
    assert!(!scenario.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A short Chocolate design of STOP into `output`: `global` options before the command, `extra`
/// after it.
fn short_design(output: &Path, global: &[&str], extra: &[&str]) -> Output {
    let mut args = global.to_vec();
    args.extend(["design", "--mission", "stop", "--method", "chocolate", "--budget", "1350", "-o"]);
    args.push(output.to_str().unwrap());
    args.extend_from_slice(extra);
    gianduja(&args)
}

/// A three-robot mission of two seconds: small enough for benchmarks of one run.
const TINY_MISSION: &str = "name = \"tiny\"\ndescription = \"small\"\nrobots = 3\nduration_s = 2\n\
    [arena]\nkind = \"dodecagon\"\n[[regions]]\nname = \"spot\"\n\
    disc = { center_m = [0.0, 0.0], radius_m = 0.3 }\n[start]\nx_m = [-0.8, 0.8]\ny_m = [-1.0, 1.0]\n\
    [objective]\nkind = \"in-region\"\nconstant = 100\ntarget = \"spot\"\n";

#[test]
fn the_sixteenth_probe_outputs_replaced_benches_and_seeds() {
    let dir = temp_dir("hostile-16");
    let at = |name: &str| dir.join(name).display().to_string();
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // `import` and `convert` replaced whatever file the output named: a plan, a mission, a design.
    let plan = write(&dir, "plan.toml", "name = \"mine\"\n");
    let mission = write(&dir, "tiny.toml", TINY_MISSION);
    let import_onto = |output: &str, extra: &[&str]| {
        let args = ["controller", "import", "--method", "chocolate", "--automode", "--nstates 1 --s0 1", "-o", output];
        gianduja(&[&args[..], extra].concat())
    };
    refused(&import_onto(&plan, &[]), "plan.toml is already there: give another output, or --force");
    refused(&gianduja(&["controller", "convert", &controller, &mission]), "tiny.toml is already there");
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "name = \"mine\"\n");
    assert_eq!(std::fs::read_to_string(&mission).unwrap(), TINY_MISSION);
    let copy = at("copy.toml");
    succeeded(&gianduja(&["controller", "convert", &controller, &copy]));
    succeeded(&gianduja(&["controller", "convert", &controller, &copy, "--force"]));
    succeeded(&import_onto(&copy, &["--force"]));
    assert!(std::fs::read_to_string(&copy).unwrap().contains("chocolate"));
    // A missing controller was "an unknown controller file extension".
    let missing = at("nosuch");
    for command in [&["controller", "show"][..], &["evaluate", "--mission", "stop", "--runs", "1"][..]] {
        refused(&gianduja(&[command, &[missing.as_str()][..]].concat()), "nosuch: no such file");
    }
    // `irace export --seed` was taken modulo 2³¹ − 1: 2147483648 became seed 1.
    for seed in ["2147483647", "2147483648", "18446744073709551615"] {
        let out =
            gianduja(&["irace", "export", "--method", "gianduja", "--mission", "stop", "--seed", seed, &at("ir")]);
        refused(&out, "expected a whole number from 0 to 2147483646 (irace's seeds)");
        assert_eq!(out.status.code(), Some(2));
    }
    succeeded(&gianduja(&[
        "irace",
        "export",
        "--method",
        "gianduja",
        "--mission",
        "stop",
        "--seed",
        "2147483646",
        &at("ir"),
    ]));
    assert!(std::fs::read_to_string(dir.join("ir/scenario.txt")).unwrap().contains("seed = 2147483646\n"));
    // `bench` options its mode ignores.
    let me = gianduja_bin().display().to_string();
    let bench = |extra: &[&str]| gianduja(&[&["bench", "--runs", "1", "--mission", &mission][..], extra].concat());
    let out = bench(&["--distributions", &me, "--rounds", "7"]);
    refused(&out, "--rounds");
    assert_eq!(out.status.code(), Some(2));
    let out = bench(&["--compare", &me, "--threads", "1,2"]);
    refused(&out, "--threads");
    assert_eq!(out.status.code(), Some(2));
    // `--compare` on a mission file blamed the older binary for printing no line of it.
    let out = bench(&["--compare", &me, "--rounds", "1"]);
    succeeded(&out);
    let table = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(table.lines().any(|l| l.starts_with("tiny ") && l.contains("gianduja")), "{table}");
    // A binary against itself: scores that tie throughout were "p 0.000 NO", and exit 1.
    let out = gianduja(&["bench", "--runs", "1", "--mission", "stop", "--distributions", &me]);
    succeeded(&out);
    let table = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(table.contains("3 of 3 agree") && !table.contains(" NO"), "{table}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_seventeenth_probe_outputs_of_other_kinds_and_edited_traces() {
    let dir = temp_dir("hostile-17");
    let at = |name: &str| dir.join(name).display().to_string();
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let mission = write(&dir, "tiny.toml", TINY_MISSION);
    let evaluate = |extra: &[&str]| {
        gianduja(
            &[&["evaluate", &controller, "--mission", &mission, "--runs", "1", "--threads", "1"][..], extra].concat(),
        )
    };
    // A trace, a replay page or the robot's logs named after another file replaced it.
    let other = at("other.gfsm");
    std::fs::copy(&controller, &other).unwrap();
    let before = std::fs::read(&other).unwrap();
    refused(&evaluate(&["--trace", &other]), "holds something that is not a trace");
    let page = write(&dir, "page.html", "<html>my notes</html>\n");
    refused(&evaluate(&["--replay", &page]), "holds something that is not a replay page");
    let trace = at("t.jsonl");
    succeeded(&evaluate(&["--trace", &trace]));
    succeeded(&evaluate(&["--trace", &trace, "--replay", &at("r.html")]));
    succeeded(&evaluate(&["--replay", &at("r.html")]));
    refused(&gianduja(&["replay", &trace, "-o", &page]), "holds something that is not a replay page");
    let runtime =
        |flag: &str| run(&runtime_bin(), &["run", &controller, "--backend", "null", "--duration", "0.2", flag, &other]);
    for flag in ["--steps", "--status"] {
        let out = runtime(flag);
        refused(&out, &format!("{flag} {other} holds something that is not a"));
        assert_eq!(out.status.code(), Some(2));
    }
    assert_eq!(std::fs::read(&other).unwrap(), before, "the controller was written over");
    assert_eq!(std::fs::read_to_string(&page).unwrap(), "<html>my notes</html>\n");
    // A right-to-left override in a controller's name reached the page's title raw.
    let bidi = dir.join("a\u{202e}lmth.exe.gfsm");
    std::fs::copy(&controller, &bidi).unwrap();
    let out = gianduja(&[
        "evaluate",
        bidi.to_str().unwrap(),
        "--mission",
        &mission,
        "--runs",
        "1",
        "--replay",
        &at("bidi.html"),
    ]);
    succeeded(&out);
    let html = std::fs::read_to_string(dir.join("bidi.html")).unwrap();
    assert!(!html.contains('\u{202e}') && html.contains("a\\\\u{202e}lmth.exe.gfsm"), "the title is not escaped");
    // Edited traces: ticks no step of the mission has, a score or a behaviour that is none.
    let text = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let edited = |name: &str, edit: &dyn Fn(&mut Vec<serde_json::Value>)| {
        let mut steps: Vec<serde_json::Value> = lines.iter().map(|l| serde_json::from_str(l).unwrap()).collect();
        edit(&mut steps);
        let body: Vec<String> = steps.iter().map(|s| s.to_string()).collect();
        write(&dir, name, &format!("{}\n", body.join("\n")))
    };
    // (Line 0 is the header.)
    let far = edited("far.jsonl", &|lines| {
        for (k, s) in lines[1..].iter_mut().enumerate() {
            s["tick"] = serde_json::json!(4_000_000_000u32 + k as u32);
        }
    });
    refused(&gianduja(&["replay", &far, "-o", &at("far.html")]), "the first step is tick 4000000000");
    let longer = edited("longer.jsonl", &|lines| {
        // Without the header's count of steps, which would catch it first.
        lines[0].as_object_mut().unwrap().remove("steps");
        let mut last = lines.last().unwrap().clone();
        last["tick"] = serde_json::json!(last["tick"].as_u64().unwrap() + 1);
        lines.push(last);
    });
    refused(
        &gianduja(&["replay", &longer, "-o", &at("l.html")]),
        "the last step is tick 21, its mission `tiny` lasts 20",
    );
    let lots = edited("lots.jsonl", &|lines| lines[3]["score"] = serde_json::json!("lots"));
    refused(&gianduja(&["replay", &lots, "-o", &at("s.html")]), "the score \"lots\" is not a number");
    let script = edited("script.jsonl", &|lines| lines[1]["robots"][0][4] = serde_json::json!("<script>"));
    refused(&gianduja(&["replay", &script, "-o", &at("b.html")]), "\"<script>\" is not a behaviour");
    assert!(!dir.join("far.html").exists() && !dir.join("b.html").exists());
    // A result's index edited was "move it back there", to a directory no design has.
    let experiment = fabricated_experiment(&dir, "edited", &["design"]);
    let result = experiment.join("designs/0000-stop-chocolate-0/result.json");
    let text = std::fs::read_to_string(&result).unwrap();
    std::fs::write(&result, text.replace("\"index\":0", "\"index\":1")).unwrap();
    refused(
        &gianduja(&["report", experiment.to_str().unwrap()]),
        "says design 0 is stop chocolate #1, which its directory 0000-stop-chocolate-0 is not: the file was edited",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn irace_scenarios_and_slurm_scripts_edited_by_hand_are_kept() {
    let dir = temp_dir("hostile-18-scripts");
    let plan_text = "methods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 1\nbudget = 1400\nseed = 1\n";
    let plan = write(&dir, "plan.toml", plan_text);
    // irace export: a scenario edited by hand, or a plan behind one of its names, was replaced
    // with a warning; an earlier export of ours is replaced, another's only with --force.
    let scenario = dir.join("scenario");
    succeeded(&irace_export("stop", &[], &scenario));
    succeeded(&irace_export("stop", &["--budget", "5000"], &scenario));
    // An exported file edited by hand (its first line kept) is known by the export's record.
    let tuned = std::fs::read_to_string(scenario.join("scenario.txt")).unwrap().replace("parallel = 1", "parallel = 8");
    std::fs::write(scenario.join("scenario.txt"), &tuned).unwrap();
    refused(&irace_export("stop", &[], &scenario), "scenario.txt: edited since `irace export` wrote it");
    assert_eq!(std::fs::read_to_string(scenario.join("scenario.txt")).unwrap(), tuned);
    std::fs::write(scenario.join("scenario.txt"), "maxExperiments = 99 # tuned by hand\n").unwrap();
    std::fs::remove_file(scenario.join(".gianduja-export")).unwrap();
    refused(&irace_export("stop", &[], &scenario), "scenario.txt: not a file of `irace export`");
    assert!(std::fs::read_to_string(scenario.join("scenario.txt")).unwrap().contains("by hand"));
    succeeded(&irace_export("stop", &["--force"], &scenario));
    let linked = dir.join("linked");
    std::fs::create_dir_all(&linked).unwrap();
    std::os::unix::fs::symlink(Path::new(&plan), linked.join("parameters.txt")).unwrap();
    refused(&irace_export("stop", &[], &linked), "parameters.txt: not a file of `irace export`");
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), plan_text, "the plan was written over");
    // experiment --slurm: scripts edited for a site (as docs/cluster.md invites) were replaced
    // by the next --slurm without a word.
    let ex = dir.join("ex");
    let slurm = |extra: &[&str]| {
        gianduja(&[&["experiment", plan.as_str(), "-o", ex.to_str().unwrap(), "--slurm"][..], extra].concat())
    };
    let first = slurm(&[]);
    succeeded(&first);
    // One design, said as one ("1 tasks of 16 cores" before).
    let said = String::from_utf8_lossy(&first.stdout).to_string();
    assert!(said.contains(": 1 task of 16 cores"), "{said}");
    succeeded(&slurm(&[]));
    let designs = ex.join("slurm/designs.sh");
    let edited = format!("{}#SBATCH --partition=long\n", std::fs::read_to_string(&designs).unwrap());
    std::fs::write(&designs, &edited).unwrap();
    refused(&slurm(&["--cpus-per-task", "4"]), "designs.sh differs from the script this would write");
    assert_eq!(std::fs::read_to_string(&designs).unwrap(), edited);
    succeeded(&slurm(&["--cpus-per-task", "4", "--force"]));
    assert!(std::fs::read_to_string(&designs).unwrap().contains("--cpus-per-task=4"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn replay_frames_replace_and_remove_only_frames() {
    let dir = temp_dir("hostile-18-frames");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // replay --frames removed files named like frames that were not (a text file, another's
    // picture), and a name it could not write failed only after earlier frames were written.
    let trace = dir.join("t.jsonl");
    succeeded(&gianduja(&[
        "evaluate",
        &controller,
        "--mission",
        "stop",
        "--runs",
        "1",
        "--trace",
        trace.to_str().unwrap(),
    ]));
    let frames = dir.join("frames");
    let replay =
        || gianduja(&["replay", trace.to_str().unwrap(), "--frames", frames.to_str().unwrap(), "--every", "600"]);
    succeeded(&replay());
    // A file named like a frame that is not one stays, and is not left among the frames either
    // (twenty-second probe: the video's glob took it in).
    std::fs::write(frames.join("frame-9999.png"), "my notes\n").unwrap();
    refused(&replay(), "frame-9999.png is there and is not a frame of `replay`");
    assert!(frames.join("frame-9999.png").exists(), "a file named like a frame was removed");
    std::fs::remove_file(frames.join("frame-9999.png")).unwrap();
    std::fs::write(frames.join("frame-notes.png"), "my notes\n").unwrap();
    refused(&replay(), "frame-notes.png is there and is not a frame of `replay`");
    std::fs::remove_file(frames.join("frame-notes.png")).unwrap();
    // A frame's picture under another name was neither refused nor removed (the thirteenth
    // session's review).
    std::fs::copy(frames.join("frame-0001.png"), frames.join("frame-0001-edited.png")).unwrap();
    refused(&replay(), "frame-0001-edited.png is there and is not a frame of `replay`");
    std::fs::remove_file(frames.join("frame-0001-edited.png")).unwrap();
    std::fs::remove_file(frames.join("frame-0001.png")).unwrap();
    std::fs::create_dir(frames.join("frame-0001.png")).unwrap();
    std::fs::remove_file(frames.join("frame-0601.png")).unwrap();
    refused(&replay(), "frame-0001.png is there and is not a frame of `replay`");
    assert!(!frames.join("frame-0601.png").exists(), "a frame was written before the refusal");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_resumed_design_says_its_checkpoint_names_a_mission_file_gone() {
    let dir = temp_dir("hostile-18-resume");
    // A resumed design whose mission file has moved: the checkpoint named it, and says so.
    let mission = write(&dir, "my.toml", TINY_MISSION);
    let design = dir.join("d.gfsm");
    let out = gianduja(&[
        "design",
        "--mission",
        &mission,
        "--method",
        "gianduja",
        "--budget",
        "1400",
        "--seed",
        "5",
        "--threads",
        "1",
        "-o",
        design.to_str().unwrap(),
        "--stop-after",
        "100",
    ]);
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    std::fs::rename(&mission, dir.join("moved.toml")).unwrap();
    let checkpoint = format!("{}.checkpoint", design.display());
    let out = gianduja(&["design", "--resume", &checkpoint]);
    refused(&out, &format!("the design of checkpoint {checkpoint} (mission {mission}, model design) cannot go on"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_names_mission_files_and_usage_errors_speak_json() {
    let dir = temp_dir("hostile-18-bench");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // bench named a mission file's rows by the built-in it copies, and the file nowhere.
    let short =
        with_line(&with_line(&builtin("missions", "stop"), "robots", "robots = 2"), "duration_s", "duration_s = 2");
    let short = write(&dir, "s1.toml", &short);
    let out = gianduja(&["bench", "--runs", "1", "--mission", &short]);
    succeeded(&out);
    let said = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(said.contains(&format!("{short}: the mission file of the rows named stop")), "{said}");
    // Usage errors under --log-format json were plain text, unlike every other error.
    let evaluate = gianduja(&["--log-format", "json", "evaluate", &controller, "--mission", "stop", "--runs", "0"]);
    let robot = run(&runtime_bin(), &["--log-format=json", "run", &controller, "--backend", "null", "--duration", "0"]);
    for (out, needle) in [(evaluate, "--runs"), (robot, "--duration is 0")] {
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        let line: serde_json::Value = serde_json::from_str(stderr(&out).trim()).expect("one JSON object");
        assert_eq!(line["level"], "ERROR");
        assert!(line["fields"]["message"].as_str().unwrap().contains(needle), "{line}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_nineteenth_probe_files_are_named_as_files() {
    let dir = temp_dir("hostile-19");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // An edited copy of STOP renamed `aggregation` was reported as the built-in `aggregation`.
    let renamed = builtin("missions", "stop").replacen("name = \"stop\"", "name = \"aggregation\"", 1);
    let renamed = with_line(&renamed, "duration_s", "duration_s = 2");
    let file = write(&dir, "renamed.toml", &renamed);
    let evaluate = |mission: &str, extra: &[&str]| {
        gianduja(
            &[&["evaluate", &controller, "--mission", mission, "--runs", "1", "--threads", "1"][..], extra].concat(),
        )
    };
    let out = evaluate(&file, &[]);
    succeeded(&out);
    let said = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(said.contains(&format!("on aggregation (file {file}) under the design model")), "{said}");
    let out = evaluate(&file, &["--format", "json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["mission_file"], file.as_str());
    let out = evaluate("stop", &["--format", "json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(json.get("mission_file").is_none(), "a built-in has no file: {json}");
    // A file whose name ends in `@reference` was "no such file".
    let at = dir.join("m@reference");
    std::fs::copy(&file, &at).unwrap();
    succeeded(&evaluate(at.to_str().unwrap(), &[]));
    // An empty name was taken: "on  under the design model".
    let unnamed = write(&dir, "unnamed.toml", &renamed.replacen("name = \"aggregation\"", "name = \"\"", 1));
    refused(&evaluate(&unnamed, &[]), "the mission's name is empty");
    // A trace that cannot be written says so once.
    if Path::new("/dev/full").exists() {
        let out = evaluate("stop", &["--trace", "/dev/full"]);
        refused(&out, "--trace: cannot write /dev/full");
        assert_eq!(stderr(&out).matches("cannot write").count(), 1, "{}", stderr(&out));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_integer_beyond_64_bits_in_a_file_is_said_to_be_out_of_range() {
    // Named after the ninth session's closing note: TOML's "invalid type: integer as i128".
    let dir = temp_dir("hostile-integers");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let design = builtin("models", "design");
    for number in ["99999999999999999999", "10000000000000000000", "-99999999999999999999"] {
        let model = write(&dir, "big.toml", &with_line(&design, "max_packets", &format!("max_packets = {number}")));
        let out = evaluate(&controller, "stop", &model);
        refused(&out, "out of range: TOML integers have 64 bits");
        assert!(stderr(&out).contains("max_packets") && !stderr(&out).contains("i128"), "{}", stderr(&out));
    }
    let mission =
        write(&dir, "m.toml", &with_line(&builtin("missions", "stop"), "robots", "robots = 99999999999999999999"));
    refused(&evaluate(&controller, &mission, "design"), "integer `99999999999999999999` is out of range");
}

#[test]
fn the_twentieth_probe_missions_that_mislabel_or_cannot_run_are_refused() {
    let dir = temp_dir("hostile-20");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let stop = builtin("missions", "stop");
    // `[model] name = ...` relabelled the design model's runs as the pseudo-reality's.
    for key in ["name = \"pseudo-reality\"", "description = \"x\""] {
        let mission = write(&dir, "m.toml", &format!("{stop}\n[model]\n{key}\n"));
        refused(&evaluate(&controller, &mission, "design"), "overrides the model's physics only");
    }
    // `messages` without a beacon to send them, and a method that hears none of them: the
    // error ended in "methods that can: " and nothing.
    let lonely = write(&dir, "lonely.toml", &format!("messages = [200]\n{stop}"));
    refused(&evaluate(&controller, &lonely, "design"), "no [beacon] to broadcast them");
    // A start area that cannot hold the robots: every run failed after a warning.
    let crowd = with_line(&with_line(&stop, "x_m", "x_m = [-0.1, 0.1]"), "y_m", "y_m = [-0.1, 0.1]");
    let crowd = write(&dir, "crowd.toml", &with_line(&crowd, "robots", "robots = 200"));
    refused(&evaluate(&controller, &crowd, "design"), "they cannot all be placed");
    // Two missions of one name were benchmarked as one, and a name with a space broke
    // `--compare`.
    let tiny = with_line(&with_line(&stop, "robots", "robots = 4"), "duration_s", "duration_s = 10");
    let copy = write(&dir, "tiny.toml", &tiny);
    refused(&gianduja(&["bench", "--runs", "1", "--mission", "stop", "--mission", &copy]), "are both named `stop`");
    let spaced = write(&dir, "spaced.toml", &tiny.replacen("name = \"stop\"", "name = \"my stop\"", 1));
    let me = gianduja_bin();
    let out =
        gianduja(&["bench", "--runs", "1", "--rounds", "1", "--mission", &spaced, "--compare", me.to_str().unwrap()]);
    succeeded(&out);
    let table = String::from_utf8_lossy(&out.stdout);
    assert_eq!(table.lines().filter(|l| l.starts_with("my stop ")).count(), 2, "{table}");
    // "cannot import the AutoMoDe string: AutoMoDe string, token 2": said once, of the option.
    let out = gianduja(&["controller", "import", "--method", "gianduja", "--automode", "--nstates 5", "-o", &copy]);
    refused(&out, "--automode: AutoMoDe string, token 2");
    assert_eq!(stderr(&out).matches("AutoMoDe string").count(), 1, "{}", stderr(&out));
    // Options whose numbers were parsed by Rust's own words ("invalid digit found in string").
    for (args, range) in [
        (&["experiment", "plan.toml", "--only", "abc"][..], "from 0 to 4294967295"),
        (&["sim-serve", "--mission", "stop", "--port", "70000"][..], "from 0 to 65535"),
        (
            &["score-tracking", "--mission", "stop", "t.csv", "--beacon-start", "99999999999"][..],
            "from 0 to 4294967295",
        ),
    ] {
        let out = gianduja(args);
        refused(&out, &format!("expected a whole number {range}"));
        assert!(!stderr(&out).contains("digit") && !stderr(&out).contains("not in 0..="), "{}", stderr(&out));
    }
    // Files' numbers too: "expected u32" said what Rust would have stored it as.
    let model = write(&dir, "m.toml", &with_line(&builtin("models", "design"), "max_packets", "max_packets = -1"));
    let out = evaluate(&controller, "stop", &model);
    refused(&out, "integer `-1`, expected a whole number from 0 to 4294967295");
}

#[test]
fn the_twentieth_probe_a_report_writes_only_over_its_own_files() {
    let dir = temp_dir("hostile-20-report");
    let root = fabricated_experiment(&dir, "own", &["design", "pseudo-reality"]);
    let report = || gianduja(&["report", root.to_str().unwrap()]);
    succeeded(&report());
    // Its own files, from the report before, are its to replace, and so are an earlier build's
    // results, written before the `optimisers` column.
    succeeded(&report());
    std::fs::write(
        root.join("results.csv"),
        "design,method,mission,index,model,run,score\n0,gianduja,stop,0,design,0,1\n",
    )
    .unwrap();
    succeeded(&report());
    assert!(
        std::fs::read_to_string(root.join("results.csv"))
            .unwrap()
            .starts_with("design,method,mission,index,model,run,score,optimisers\n")
    );
    // One's own table that begins with the same columns is not a report's (found by the
    // fifteenth session's review: the header was matched as a prefix of the line).
    let mine = "design,method,mission,index,model,run,score,notes\n0,gianduja,stop,0,design,0,1,good\n";
    std::fs::write(root.join("results.csv"), mine).unwrap();
    refused(&report(), "holds something that is not a report's results");
    assert_eq!(std::fs::read_to_string(root.join("results.csv")).unwrap(), mine);
    std::fs::remove_file(root.join("results.csv")).unwrap();
    succeeded(&report());
    let figure = std::fs::read_dir(root.join("figures")).unwrap().next().unwrap().unwrap().path();
    for (path, needle) in [
        (root.join("report.md"), "holds something that is not a report"),
        (root.join("results.csv"), "holds something that is not a report's results"),
        (figure.clone(), "holds something that is not a report's figure"),
    ] {
        let before = std::fs::read(&path).unwrap();
        std::fs::write(&path, "my notes\n").unwrap();
        refused(&report(), needle);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "my notes\n");
        std::fs::write(&path, before).unwrap();
    }
    // A `figures` that is a link was written through, onto the files it points at.
    let elsewhere = dir.join("elsewhere");
    std::fs::rename(root.join("figures"), &elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, root.join("figures")).unwrap();
    refused(&report(), "is a symbolic link");
}

#[test]
fn the_twenty_first_probe_paths_said_on_the_standard_output_are_printable() {
    // `experiment -o`, `irace export` and the other "wrote" lines printed a name's escape
    // sequences and line breaks raw, where errors showed them escaped.
    let dir = temp_dir("hostile-21-stdout");
    let weird = dir.join("ex\u{1b}[31mRED\nl2");
    let plan = dir.join("plan.toml");
    std::fs::write(&plan, include_str!("../../plans/smoke.toml")).unwrap();
    let outputs = [
        gianduja(&["experiment", plan.to_str().unwrap(), "-o", weird.to_str().unwrap(), "--robot-schedule"]),
        gianduja(&[
            "irace",
            "export",
            "--method",
            "gianduja",
            "--mission",
            "stop",
            weird.join("irace").to_str().unwrap(),
        ]),
    ];
    for out in outputs {
        succeeded(&out);
        let said = String::from_utf8_lossy(&out.stdout);
        assert!(!said.contains('\u{1b}') && said.contains("ex\\u{1b}[31mRED\\nl2"), "{said:?}");
        assert_eq!(said.lines().count(), 1, "{said:?}");
    }
}

#[test]
fn the_twenty_first_probe_usage_and_device_mistakes_are_said_plainly() {
    // `replay` named both outputs as required; either one is.
    let dir = temp_dir("hostile-21-usage");
    let trace = dir.join("t.jsonl");
    for args in [&["replay", trace.to_str().unwrap()][..], &["replay", trace.to_str().unwrap(), "--every", "5"]] {
        refused(&gianduja(args), "<--output <OUTPUT>|--frames <DIR>>");
    }
    // A directory as the older binary was "cannot run it: Permission denied".
    for option in ["--compare", "--distributions"] {
        let out = gianduja(&["bench", option, dir.to_str().unwrap(), "--mission", "stop", "--runs", "1"]);
        refused(&out, "is a directory: give the older `gianduja` binary itself");
    }
    // A file that is no terminal device as the serial port was "Not a typewriter".
    let out = run(&runtime_bin(), &["stop-wheels", "--serial", trace.with_extension("toml").to_str().unwrap()]);
    std::fs::write(trace.with_extension("toml"), "not a port\n").unwrap();
    let out_file = run(&runtime_bin(), &["stop-wheels", "--serial", trace.with_extension("toml").to_str().unwrap()]);
    refused(&out_file, "it is not a serial port (a terminal device such as /dev/ttyS0");
    refused(&out, "cannot open the serial port");
}

#[test]
fn the_twenty_first_probe_model_mistakes_have_their_line() {
    let dir = temp_dir("hostile-21-model");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    // A model file's mistake named its key only, where a mission file's had its line.
    let model = dir.join("m.toml");
    std::fs::write(&model, builtin("models", "pseudo-reality").replace("max_packets = 0", "max_packets = 1e3"))
        .unwrap();
    let out = gianduja(&["evaluate", &controller, "--mission", "stop", "--model", model.to_str().unwrap()]);
    refused(&out, "m.toml: TOML parse error at line");
    refused(&out, "| max_packets = 1e3");
    // A count was said to take up to 18446744073709551615, where its own check allows 1 to 200.
    let mission = dir.join("two.toml");
    std::fs::write(&mission, builtin("missions", "stop").replacen("robots = 20", "robots = \"two\"", 1)).unwrap();
    let out = gianduja(&["evaluate", &controller, "--mission", mission.to_str().unwrap()]);
    refused(&out, "invalid type: string \"two\", expected a whole number");
    assert!(!stderr(&out).contains("18446744073709551615"), "{}", stderr(&out));
    // A mistake in a mission file's [model] table named the mission, not the file.
    let beacon = dir.join("bs.toml");
    let text = builtin("missions", "beacon-stop").replacen("rab = { range_m = 0.6 }", "rab = { range_m = -1 }", 1);
    std::fs::write(&beacon, text).unwrap();
    let out = gianduja(&["evaluate", &controller, "--mission", beacon.to_str().unwrap()]);
    refused(
        &out,
        &format!("mission file {}: model design with the overrides of mission beacon-stop", beacon.display()),
    );
}

#[test]
fn the_twenty_second_probe_ignored_options_standard_output_and_older_binaries() {
    let dir = temp_dir("hostile-22");
    let controller = import(&dir, "c", "gianduja", EXPLORER);
    let config = write(&dir, "argos.toml", "bogus = 1\n");
    // --argos-config without --engine argos was ignored, even when the file was wrong.
    refused(
        &gianduja(&["evaluate", &controller, "--mission", "stop", "--runs", "1", "--argos-config", &config]),
        "--argos-config applies only with --engine argos",
    );
    // `-` and standard output as a controller output were sent from one message to another.
    let automode = "--nstates 1 --s0 1 --brd0 0 --n0 0";
    for output in ["-", "/dev/stdout"] {
        for args in [
            &["controller", "convert", &controller, output][..],
            &["controller", "import", "--method", "gianduja", "--automode", automode, "-o", output, "--force"],
        ] {
            refused(
                &gianduja(args),
                "standard output has none: to print a controller, use `gianduja controller export",
            );
        }
    }
    let design = ["design", "--mission", "stop", "--method", "gianduja", "--budget", "2000", "-o"];
    refused(&gianduja(&[&design[..], &["-"]].concat()), "-: a controller file's form comes from its extension");
    refused(&gianduja(&[&design[..], &["/dev/stdout"]].concat()), "is not a regular file (a FIFO or a device)");
    // What is no older gianduja binary is said to be one before any round (the probe's
    // `/bin/true`, and an older build that cannot start).
    let runtime = runtime_bin();
    let script = |name: &str, text: &str| {
        use std::os::unix::fs::PermissionsExt;
        let path = write(&dir, name, text);
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        path
    };
    let banner = script("banner", "#!/bin/sh\necho 'a banner'\n");
    let broken = script("broken", "#!/bin/sh\necho 'libfoo.so: cannot open shared object' >&2\nexit 127\n");
    for (old, said) in [
        (banner.as_str(), "is not a `gianduja` binary (its --version says: a banner)"),
        (broken.as_str(), "--version failed (exit status: 127): libfoo.so: cannot open shared object"),
        (runtime.to_str().unwrap(), "is not a `gianduja` binary (its --version says: epuck-runtime"),
        ("/nonexistent/gianduja", "the older binary /nonexistent/gianduja: cannot run it"),
    ] {
        for option in ["--compare", "--distributions"] {
            let out = gianduja(&["bench", option, old, "--mission", "stop", "--runs", "2"]);
            refused(&out, said);
            assert!(!stderr(&out).contains("round 1"), "{}", stderr(&out));
        }
    }
    // A robot's id: what is wrong with its number, and where to give one.
    refused(
        &gianduja(&["swarm", "status", "--robot", "10.0.1.256"]),
        "robot 10.0.1.256: cannot tell its id from its name or host (256 is beyond the ids 0 to 255): give it an \
         `id` in a robots file",
    );
    refused(&gianduja(&["swarm", "status"]), "<--robot <HOST>|--robots <FILE>>");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_twenty_third_probe_figures_of_one_name_and_figures_not_a_report_s() {
    let dir = temp_dir("hostile-23");
    // Two missions whose figures had one file name: the second's boxplot drew over the first's
    // (the stem of `mini2.toml` is `mini2-toml-` and its checksum, a file name of its own).
    write(&dir, "mini2.toml", TINY_MISSION);
    write(&dir, "mini2-toml-e8dedf7a", &TINY_MISSION.replace("robots = 3", "robots = 4"));
    write(
        &dir,
        "twins.toml",
        "methods = [\"gianduja\"]\nmissions = [\"mini2.toml\", \"mini2-toml-e8dedf7a\"]\ndesigns = 1\nbudget = 1400\nseed = 1\n",
    );
    let out = run_in(&gianduja_bin(), &dir, &["experiment", "twins.toml", "-o", "ex"]);
    refused(&out, "whose figures would have one file name");
    // A report replaced, or removed as stale, a drawing of one's own under a figure's name.
    let root = fabricated_experiment(&dir, "own", &["design"]);
    let report = || gianduja(&["report", root.to_str().unwrap()]);
    succeeded(&report());
    let figures = root.join("figures");
    let mine = "<svg xmlns=\"http://www.w3.org/2000/svg\"><circle r=\"4\"/></svg>\n";
    std::fs::write(figures.join("controller-0099.svg"), mine).unwrap();
    succeeded(&report());
    assert_eq!(std::fs::read_to_string(figures.join("controller-0099.svg")).unwrap(), mine, "removed as stale");
    std::fs::write(figures.join("controller-0000.svg"), mine).unwrap();
    refused(&report(), "controller-0000.svg holds something that is not a report's figure");
    assert_eq!(std::fs::read_to_string(figures.join("controller-0000.svg")).unwrap(), mine, "replaced");
    std::fs::remove_file(figures.join("controller-0000.svg")).unwrap();
    // A result that is a link to nowhere was left out of the report without a word.
    let result = std::fs::read_dir(root.join("designs")).unwrap().next().unwrap().unwrap().path().join("result.json");
    std::fs::remove_file(&result).unwrap();
    std::os::unix::fs::symlink("nowhere.json", &result).unwrap();
    refused(&report(), "result.json");
    // The exported irace runner names its files after its first arguments: no path.
    let scenario = dir.join("irace");
    succeeded(&gianduja(&["irace", "export", "--mission", "stop", "--method", "gianduja", scenario.to_str().unwrap()]));
    let runner = |config: &str, instance: &str| {
        Command::new(scenario.join("target-runner"))
            .current_dir(&scenario)
            .args([config, "1", "123", instance, "--nstates", "1", "--s0", "1", "--brd0", "0"])
            .output()
            .unwrap()
    };
    refused(&runner("/../../evil", "380290308"), "the configuration id must be letters, digits or _, not /../../evil");
    refused(&runner("1", "12;x"), "the instance must be a number (a simulation seed), not 12;x");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_twenty_third_probe_s_leftovers() {
    let dir = temp_dir("hostile-23b");
    // `--paper 15` is more designs than the paper has: said before any ARGoS3 configuration is read.
    refused(
        &gianduja(&["parity", "--paper", "15"]),
        "--paper 15: the paper gives at most 14 designs per mission and method",
    );
    // An `.automode` file of several lines: the token's line and column in the file.
    let file = write(&dir, "lines.automode", "# method: gianduja\n--nstates 1\n--s0 0 --rwm0 0.5\n--brd0 0\n");
    let out = gianduja(&["controller", "convert", &file, dir.join("out.toml").to_str().unwrap()]);
    refused(&out, "token 6 `0.5` (line 3, column 15)");
    refused(&out, "parameter `rwm` is 0, expected an integer in [1, 100] (`0.5` truncated");
    // A key before `--nstates` is outside every state's block.
    let file = write(&dir, "early.automode", "# method: gianduja\n--brd0 0 --nstates 1 --s0 0 --rwm0 5\n");
    let out = gianduja(&["controller", "convert", &file, dir.join("out.toml").to_str().unwrap()]);
    refused(&out, "needs `--brd0` in its block; the `--brd0` at token 1 is outside it");
    // Not a controller: its first bytes in hex and as text.
    let file = write(&dir, "text.gfsm", "hello\n");
    refused(&gianduja(&["controller", "show", &file]), "it starts with the bytes 68 65 6c 6c (`hell`)");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_twenty_seventh_probe_messages_name_what_the_command_takes() {
    let dir = temp_dir("hostile-27");
    let golden = |name: &str| {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/golden").join(name).display().to_string()
    };
    // An AutoMoDe file without its method: `evaluate` takes no --method.
    let exported = gianduja(&["controller", "export", "--format", "automode", &golden("chocolate-v1.gfsm")]);
    succeeded(&exported);
    let bare = write(&dir, "bare.automode", &String::from_utf8_lossy(&exported.stdout));
    let out = gianduja(&["evaluate", "--mission", "aggregation", "--runs", "1", &bare]);
    refused(&out, "start the file with a line `# method: NAME`");
    assert!(!stderr(&out).contains("--method"), "{}", stderr(&out));
    // A model file is named as itself in a mission's [model] error, its `name` being a built-in's.
    let model = write(&dir, "mymodel.toml", &builtin("models", "pseudo-reality"));
    let mission = write(&dir, "st.toml", &(builtin("missions", "stop") + "\n[model]\nrab = { range_m = nan }\n"));
    let out = evaluate(&golden("gianduja3-v1.gfsm"), &mission, &model);
    refused(&out, &format!("model pseudo-reality (file {model}) with the overrides of mission stop"));
    // Random search's minimum alone, not the table of the methods' own searches.
    let out = gianduja(
        &["design", "--mission", "aggregation", "--method", "chocolate", "--optimizer", "random"]
            .into_iter()
            .chain(["--budget", "5", "-o", &dir.join("z.gfsm").display().to_string()])
            .collect::<Vec<_>>(),
    );
    refused(&out, "random search needs at least 10 simulations for chocolate");
    assert!(!stderr(&out).contains("Smallest budgets"), "{}", stderr(&out));
    std::fs::remove_dir_all(&dir).unwrap();
}
