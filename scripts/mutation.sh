#!/usr/bin/env bash
# Mutation testing (mutmut 3) of the physics and control modules with the fast tests that cover
# them: every plausible one-line bug mutmut makes in a module (an operator, a constant, a
# dropped argument, ...) must make one of that module's tests fail.
#
#   scripts/mutation.sh                  every module of the table below, one after the other
#   scripts/mutation.sh sensing/lockin   one module (or several), by its path under feeder_model/
#   scripts/mutation.sh --list           the modules and their test files
#   MUTATION_SAMPLE=300 scripts/mutation.sh control/controller
#                                        a seeded random sample of 300 of the module's mutants
#                                        (MUTATION_SEED, default 17): for the modules whose every
#                                        mutant takes seconds of closed-loop tests (hours in all);
#                                        the score line then gives the sample's Wilson 95 % interval
#   MUTATION_TIMEOUT_MULTIPLIER=20 ...   the timeout's factor (default 4; see below)
#   MUTATION_NAMES=FILE scripts/mutation.sh MODULE
#                                        only the mutants named in FILE, one a line (a sample's
#                                        survivors again, once tests for them are written)
#   (modules in FRESH below, whose tests start a foxglove-sdk server, run each mutant in a fresh
#   test process instead of mutmut's forked children; with MUTATION_SAMPLE or MUTATION_NAMES)
#   MUTATION_FRESH=1 does the same for any module (a forked run's timeouts checked again)
#
# Each module runs in its own scratch copy of the tracked files (.mutation/<module>/, ignored
# by git; the work tree is never modified), one test process at a time (--max-children 1: the
# machine is shared), and prints mutmut's per-mutant results and a score line
#   sensing/lockin: 97 mutants, 90 killed, 7 survived, 0 timeout, 0 other -> 92.8 %
# Not part of the test suite (a module takes minutes to an hour). Needs the `mutation` extra
# (scripts/setup_venv.sh installs it). Survivors: `cd .mutation/<module> && mutmut show NAME`.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=$("$root/scripts/setup_venv.sh")
children=${MUTATION_CHILDREN:-1}
sample=${MUTATION_SAMPLE:-}
seed=${MUTATION_SEED:-17}
names_file=${MUTATION_NAMES:-}
[ -z "$names_file" ] || names_file=$(realpath "$names_file")

# module (under feeder_model/) -> the test files that exercise it (fast ones only)
declare -A TESTS=(
  [core/matrices]="tests/test_model_physics.py tests/test_model_paper.py"
  [core/modal]="tests/test_model_physics.py tests/test_model_paper.py"
  [core/outputs]="tests/test_model_physics.py tests/test_phases_and_outputs.py tests/test_cli.py"
  [core/drive]="tests/test_drive_limits.py tests/test_model_physics.py tests/test_phases_and_outputs.py"
  [conveying/track]="tests/test_conveying.py"
  [conveying/solver]="tests/test_conveying.py"
  [conveying/fixed_step]="tests/test_conveying.py"
  [core/parameters]="tests/test_parameters.py"
  [core/typed_settings]="tests/test_typed_settings.py tests/test_stream_lockin.py tests/test_lockin.py"
  [dynamics/waveforms]="tests/test_waveforms.py tests/test_periodic.py"
  [dynamics/periodic]="tests/test_periodic.py"
  [dynamics/time_domain]="tests/test_time_domain.py"
  [sensing/lockin]="tests/test_lockin.py"
  [plant/virtual_feeder]="tests/test_lockin.py tests/test_closed_loop.py"
  [control/controller]="tests/test_controller.py tests/test_voltage_drive.py tests/test_mutation_control.py"
  [control/search]="tests/test_controller_parts.py tests/test_controller.py tests/test_mutation_control.py"
  [control/amplitude_loop]="tests/test_controller_parts.py tests/test_controller.py"
  [control/tracker]="tests/test_controller_parts.py tests/test_controller.py"
  [control/load_estimator]="tests/test_controller_parts.py tests/test_controller.py tests/test_mutation_control.py"
  [control/inputs]="tests/test_controller_parts.py tests/test_controller.py tests/test_mutation_control.py"
  [control/states]="tests/test_controller.py tests/test_voltage_drive.py tests/test_mutation_control.py"
  [control/closed_loop]="tests/test_closed_loop.py"
  [control/supervision]="tests/test_controller.py"
  [sensing/stream_lockin]="tests/test_stream_lockin.py"
  [control/voltage_drive]="tests/test_voltage_drive.py"
  [plant/virtual_supply]="tests/test_voltage_drive.py"
  [control/track_drive]="tests/test_track_drive.py"
  [plant/raw_link]="tests/test_raw_link.py"
  [sensing/stream_health]="tests/test_raw_link.py"
  [sensing/pairing]="tests/test_stamp_pairs.py"
  [plant/station_feeder]="tests/test_station_feeder.py"
  [station/track_control]="tests/test_station_control.py tests/test_track_drive.py"
  [station/feed]="tests/test_station.py"
  [station/simulation]="tests/test_station.py tests/test_station_feeder.py"
  [station/settings]="tests/test_station_settings.py tests/test_station.py tests/test_station_cli.py"
  [electromagnet/coil]="tests/test_coil_checks.py tests/test_electromagnet.py"
  [electromagnet/steady_state]="tests/test_electromagnet.py tests/test_mutation_steady_state.py"
  [electromagnet/transient]="tests/test_electromagnet.py tests/test_mutation_transient.py"
  [measurement/frf_estimation]="tests/test_identify.py tests/test_mutation_frf.py"
  [measurement/modal_fit]="tests/test_identify.py tests/test_modal_selection.py tests/test_identify_impact.py tests/test_mutation_modal.py"
  [measurement/identification]="tests/test_identify.py tests/test_identify_impact.py tests/test_identify_hardening.py tests/test_mutation_identify.py"
  [measurement/readers]="tests/test_identify.py tests/test_identify_hardening.py tests/test_mutation_readers.py"
  [measurement/records]="tests/test_identify.py tests/test_mutation_records.py"
  [studies/distributions]="tests/test_distributions.py tests/test_studies.py"
  [studies/sampling]="tests/test_studies.py tests/test_mutation_sampling.py"
  [studies/evaluation]="tests/test_studies.py tests/test_mutation_evaluation.py"
  [studies/montecarlo]="tests/test_studies.py tests/test_mutation_montecarlo.py"
  [studies/sobol]="tests/test_studies.py tests/test_mutation_sobol.py"
  [studies/spec]="tests/test_studies.py tests/test_mutation_spec.py"
  [studies/reports]="tests/test_studies.py tests/test_mutation_reports.py"
  [studies/retune]="tests/test_studies.py tests/test_mutation_retune.py"
  [studies/execution]="tests/test_studies.py tests/test_mutation_execution.py"
  [batch/arrays]="tests/test_batch.py"
  [batch/kernel]="tests/test_batch.py"
  [batch/chunk_solver]="tests/test_batch.py"
  [batch/feed]="tests/test_batch.py"
  [batch/predict]="tests/test_batch.py"
  # issue 25, new modules (mutb)
  [assembly/oee]="tests/test_mutation_assembly.py tests/test_assembly.py tests/test_assembly_cli.py"
  [assembly/machine]="tests/test_mutation_assembly.py tests/test_assembly.py tests/test_assembly_cli.py"
  [assembly/feeders]="tests/test_mutation_assembly.py tests/test_assembly.py"
  [assembly/orientation]="tests/test_mutation_assembly.py tests/test_assembly_orientation.py"
  [assembly/shift]="tests/test_mutation_assembly.py tests/test_assembly.py"
  [assembly/assembly_file]="tests/test_mutation_assembly.py tests/test_assembly_cli.py"
  [files/measured_data]="tests/test_mutation_files.py"
  [files/measured_reader]="tests/test_mutation_files.py tests/test_config_files.py"
  [files/params_writer]="tests/test_mutation_files.py"
  [files/config_files]="tests/test_mutation_files.py tests/test_config_files.py"
  [files/rcl_yaml]="tests/test_mutation_files.py tests/test_config_files.py"
  [files/bags]="tests/test_bags.py tests/test_mutation_readers.py"
  [service/checks]="tests/test_mutation_service.py tests/test_status_checks.py tests/test_service.py"
  [service/feeder_service]="tests/test_mutation_service.py tests/test_service.py tests/test_electromagnet_service.py"
  [control/supply_check]="tests/test_voltage_drive.py tests/test_mutation_control.py"
  [control/settings]="tests/test_mutation_control.py tests/test_controller_parts.py"
  [control/output]="tests/test_mutation_control.py tests/test_controller_parts.py"
  [control/model_terms]="tests/test_mutation_control.py tests/test_controller_parts.py"
  [conveying/maps]="tests/test_convey_cli.py tests/test_mutation_conveying.py"
  # issue 25, new modules (mutc)
  [analysis/calibration]="tests/test_analysis_calibration.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/tuning]="tests/test_analysis_tuning.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/feed_tuning]="tests/test_feed_tuning.py tests/test_mutation_analysis.py"
  [analysis/voltage_tuning]="tests/test_electromagnet_cli.py tests/test_mutation_analysis.py"
  [analysis/validation]="tests/test_analysis_validation.py tests/test_mutation_analysis.py"
  [analysis/sweep]="tests/test_analysis_sweep.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/local_sensitivity]="tests/test_analysis_sensitivity.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/design_studies]="tests/test_analysis_compare.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/comparison]="tests/test_analysis_compare.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/impact]="tests/test_analysis_calibration.py tests/test_analysis_cli.py tests/test_mutation_analysis.py"
  [analysis/inertance]="tests/test_analysis_validation.py tests/test_mutation_analysis.py"
  [analysis/quantities]="tests/test_analysis_compare.py tests/test_mutation_analysis.py"
  # issue 25, new modules (muta)
  [bowl/reduction]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/fe]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/geometry]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/modes]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/mesh]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/results]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/recovery]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/build]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [bowl/cache]="tests/test_bowl_fe.py tests/test_mutation_bowl.py"
  [core/coupling]="tests/test_bowl_coupling.py tests/test_mutation_coupling.py"
  [core/response]="tests/test_response_paths.py tests/test_bowl_coupling.py tests/test_model_physics.py"
  [model_bowl]="tests/test_bowl_coupling.py tests/test_mutation_coupling.py"
  [batch/flexible]="tests/test_bowl_coupling.py tests/test_mutation_coupling.py"
  [model]="tests/test_model_physics.py tests/test_model_paper.py tests/test_phases_and_outputs.py tests/test_mutation_model.py tests/test_bowl_coupling.py"
  [core/status]="tests/test_status_checks.py"
  [core/monitoring]="tests/test_mutation_core.py"
  [core/node_settings]="tests/test_mutation_core.py"
  [core/old_spellings]="tests/test_mutation_core.py"
  # issue 25, new modules (mutd)
  [view/snapshot]="tests/test_view_line.py tests/test_mutation_view.py"
  [view/channels]="tests/test_view_line.py tests/test_mutation_view.py"
  [view/schemas]="tests/test_mutation_view.py tests/test_view_layout.py"
  [view/line_file]="tests/test_view_line.py tests/test_mutation_view.py tests/test_mutation_view_line.py"
  [view/feeder_run]="tests/test_view_line.py tests/test_mutation_view.py tests/test_mutation_view_line.py"
  [view/operator]="tests/test_view_line.py tests/test_mutation_view.py"
  [view/topic_feeder]="tests/test_mutation_view.py"
  [view/layout]="tests/test_view_layout.py tests/test_mutation_view.py tests/test_mutation_view_line.py"
  [view/line_runner]="tests/test_view_line.py tests/test_mutation_view.py tests/test_mutation_view_line.py tests/test_mutation_view_runner.py"
  [view/page_server]="tests/test_mutation_view_page_server.py tests/test_view_page_server.py"
  [view/server]="tests/test_mutation_view_server_parts.py tests/test_mutation_view_server.py"
  [view/live]="tests/test_mutation_view_live.py tests/test_mutation_view.py"
  [cli/common]="tests/test_cli.py tests/test_hardening_cli.py tests/test_mutation_cli.py"
  [cli/bowl]="tests/test_bowl_coupling.py tests/test_mutation_cli.py"
  [cli/supply]="tests/test_electromagnet_cli.py tests/test_mutation_cli.py"
  [cli/station]="tests/test_station_cli.py tests/test_mutation_cli.py"
  [cli/assembly]="tests/test_assembly_cli.py tests/test_mutation_cli.py tests/test_mutation_cli_tables.py"
  # (fifth session, m5f: the view command in process with its line, live view and page
  # replaced by recorders, tests/test_mutation_cli_tables.py: no server, no FRESH)
  [cli/view]="tests/test_mutation_cli_tables.py tests/test_mutation_cli.py"
  [ros/sigint]="tests/test_sigint.py"
  # issue 25, new modules (mue): the CLI modules without a row; their tests call
  # feeder_model.cli.main.main(argv) in process (tests/cli_support.py), so mutmut reaches them
  [cli/main]="tests/test_cli.py tests/test_cli_package.py tests/test_mutation_cli.py tests/test_mutation_cli_commands.py"
  [cli/core_commands]="tests/test_cli.py tests/test_hardening_cli.py tests/test_mutation_cli.py tests/test_mutation_cli_commands.py"
  [cli/simulate]="tests/test_simulate_cli.py tests/test_electromagnet_cli.py tests/test_mutation_cli.py tests/test_mutation_cli_commands.py"
  [cli/identify]="tests/test_identify.py tests/test_identify_hardening.py tests/test_mutation_cli.py tests/test_mutation_cli_commands.py"
  [cli/convey]="tests/test_convey_cli.py tests/test_mutation_cli.py tests/test_mutation_cli_commands.py"
  [cli/analysis_commands]="tests/test_analysis_cli.py tests/test_electromagnet_cli.py tests/test_hardening_cli.py tests/test_mutation_cli.py tests/test_mutation_cli_tables.py"
  [cli/tolerance_commands]="tests/test_studies_hardening.py tests/test_studies_scale.py tests/test_mutation_cli.py tests/test_mutation_cli_tables.py"
  [cli/tune_feed]="tests/test_feed_tuning.py tests/test_mutation_cli.py tests/test_mutation_cli_tables.py"

  # issue 25, new modules (mub)
  [analysis/bowl_fit]="tests/test_mutation_bowl_lab.py tests/test_bowl_calibration_pipeline.py"
  [measurement/bowl_modes]="tests/test_mutation_bowl_lab.py tests/test_bowl_calibration_pipeline.py"
  # issue 25, fifth session (m5d): the subprotocol front before an independent websockets
  # server (tests/test_mutation_view_front.py) and before the SDK's (the server tests)
  [view/subprotocol_front]="tests/test_mutation_view_front.py tests/test_view_subprotocols.py"
)
# and a pytest -k selection where a test file also holds slow tests: for dynamics/waveforms,
# the simulations of tests/test_periodic.py (1-3 s each on an idle core, run for every mutant of
# the drive program: tests/test_waveforms.py checks the program by hand). dynamics/periodic
# runs all of tests/test_periodic.py: its settling-time tests are the only ones of settling_time.
# dynamics/time_domain leaves out the 8 s schedule sweep against solve_ivp (the schedule's phase
# and its hold are checked in closed form by the others).
# The studies modules but distributions leave out the three tests of tests/test_studies.py's
# tolerance fixture (three CLI studies, one on two Dask workers: past the timeout under mutmut's
# tracing, so that their timeouts said only that the fixture is slow); tests/test_mutation_*.py
# check those modules directly.
declare -A SELECT=(
  [dynamics/waveforms]="not long_simulation and not settling_time_equals_simulated and not after_a_ramp"
  [control/supervision]="noise_meter or watchdog"
  [dynamics/time_domain]="not schedule_sweep_matches_ode"
  [control/controller]="not slow"
  [control/search]="not slow"
  [control/amplitude_loop]="not frequency_tracking_does_not_need_the_load_estimate and not hammering_target and not low_max_current"
  [control/tracker]="not frequency_tracking_does_not_need_the_load_estimate and not hammering_target and not low_max_current"
  [control/load_estimator]="not slow"
  [control/inputs]="not slow"
  [control/states]="not slow"
  [studies/sampling]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/evaluation]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/montecarlo]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/sobol]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/spec]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/reports]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/retune]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  [studies/execution]="not yield_equals_the_exact and not same_seed_gives_the_same_json and not retune_share_equals"
  # issue 25, new modules (mutb)
  # (each leaves out the tests marked slow in its files: the CLI's JSON-and-chart run, the
  # calibrate run, the chaotic-motion service run, the voltage drive's long simulations)
  [assembly/oee]="not json_holds_the_issue_s_keys"
  [assembly/machine]="not json_holds_the_issue_s_keys"
  [assembly/feeders]="not json_holds_the_issue_s_keys"
  [assembly/orientation]="not json_holds_the_issue_s_keys"
  [assembly/shift]="not json_holds_the_issue_s_keys"
  [assembly/assembly_file]="not json_holds_the_issue_s_keys"
  [files/config_files]="not calibrate_out_applies_in_any_namespace"
  [files/measured_reader]="not calibrate_out_applies_in_any_namespace"
  [files/rcl_yaml]="not calibrate_out_applies_in_any_namespace"
  [control/supply_check]="not slow"
  [conveying/maps]="not slow"
  # issue 25, new modules (mutc): the in-process CLI tests of tests/test_analysis_cli.py but the
  # validation report and the figures (9-18 s each, matplotlib); tests/test_feed_tuning.py's CLI
  # test runs a subprocess (6 s, which mutmut's trampoline does not reach)
  [analysis/calibration]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/tuning]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/sweep]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/local_sensitivity]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/design_studies]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/comparison]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/impact]="not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and not sweep_json_csv_and_plot and not every_command_has_help"
  [analysis/feed_tuning]="not cli_json_keys_units_and_values"
  # issue 25, new modules (muta): the FE tests marked slow (-k matches markers) left out
  [core/coupling]="not slow"
  [core/response]="not slow"
  [model_bowl]="not slow"
  [batch/flexible]="not slow"
  [model]="not slow"
  # the geometry's checks and the tests that read its derived dimensions (every FE test builds a
  # BowlGeometry, so each mutant would rerun all of them: minutes per mutant)
  [bowl/geometry]="refused or accepted or derived or bad_geometry or graded or element_cap or smeared or interface_block or the_full_model"
  [bowl/modes]="positive_peak or clamped_spectrum or kirchhoff or nafems or the_full_model or bounds or only_axisymmetric or symmetric or rigid_body or harmonic"
  [bowl/mesh]="graded or element_cap or smeared or interface_block or kirchhoff or the_full_model or sha256"
  [bowl/results]="meridian or flat_bowls or refuses_what or quadratic or say_what or displacement or cache_hit"
  [bowl/recovery]="meridian or flat_bowls or refuses_what or quadratic or say_what or displacement or cache_hit"
  [bowl/build]="clamped or not_a_frequency or cache or key or the_full_model or interface_block"
  # (bowl/cache leaves out the warnings' stack-level test: mutmut's trampoline adds a frame
  # between the caller and cached_bowl, so that test fails on the unmutated code under mutmut;
  # a stacklevel mutant is checked by hand in a plain copy of the package)
  [bowl/cache]="(cache or key or unwritable or inconsistent or types or mismatched or changed_parameter) and not warnings_point_at_the_call"
  # issue 25, new modules (mutd)
  [cli/common]="not console_entry_point and not module_entry_point and not closed_pipe"
  [cli/bowl]="not fe_rim_moves and not fe_rigid_limit and not reduction_keeps and not harmonics_above_zero and not flexible_presets and not bowl_fit_recovers"
  [cli/station]="not json_has_exactly_the_issue_keys and (station or every_option)"
  [cli/assembly]="not the_json_holds and (assembly or every_option)"
  [cli/view]="view or every_option"
  [ros/sigint]="not console_script"
  # issue 25, new modules (mue): the tests marked slow left out (-k matches markers), the
  # subprocess tests (mutmut's stats never see what a subprocess calls), and of
  # tests/test_mutation_cli.py only the command's own tests (-k matches the test files' names)
  [cli/main]="not slow and not console_entry_point and not module_entry_point and not closed_pipe and not loads_no_other and (test_cli or cli_package or every_option or modes_text or predict_text or version or usage_error or run_s_bad_input or shut_pipe or tuple_of_commands or cli_commands)"
  [cli/core_commands]="not console_entry_point and not module_entry_point and not closed_pipe and (test_cli or hardening or every_option or modes_text or predict_text or cli_commands)"
  [cli/supply]="supply or voltage_paths or every_option"
  [cli/simulate]="not slow and not tune_by_voltage and not tune_warns and (simulate or voltage_paths or every_option or cli_commands)"
  [cli/identify]="not slow and (identify or every_option or cli_commands)"
  [cli/convey]="not slow and (convey or every_option or cli_commands)"
  [cli/analysis_commands]="not slow and not validate_writes_the_report and not matplotlib_is_imported_only_for_plots and (analysis_cli or hardening or tune or every_option or impact or sensitivity or compare or calibrate or option_the_run_would_ignore)"
  [cli/tolerance_commands]="not slow and (studies or every_option or tolerance or retune)"
  [cli/tune_feed]="not slow and (feed or every_option)"

  # issue 25, new modules (mub): the bowl pipeline's lab record (an FE impact simulation, 40 s
  # at 4 kHz) and its identify/calibrate runs are marked slow (-k matches markers; and names:
  # test_a_record_too_slow_... is fast and not marked, so it is selected by name, m5b)
  [analysis/bowl_fit]="not slow or record_too_slow"
  [measurement/bowl_modes]="not slow or record_too_slow"
  # issue 25, fifth session (m5b): the service's conveying and status tests reach the checks
  # (tests/test_service.py but its slow chaotic-motion run)
  [service/checks]="not chaotic_part_motion"
  # and the voltage drive's service tests but the search for a hammering voltage (the coil's
  # transient at up to 24 voltages: 1 s idle, 43 s under load; the gap levels are checked on
  # stand-in steady states in tests/test_mutation_service.py)
  [service/feeder_service]="not chaotic_part_motion and not hammering_diagnostics"
  # issue 25, fifth session (m5d): the Lichtblick client's 90 s runs are marked slow
  [view/subprotocol_front]="not slow"
  # the live view's tests against a stand-in server (no foxglove-sdk server: forked children
  # are safe) and the feeder kinds of tests/test_mutation_view.py, not its other 200
  [view/live]="test_mutation_view_live or feeder_kinds"
  # the package-data test reads setup.py, which mutmut's mutants/ copy does not hold
  [view/page_server]="not every_page_file_is_package_data"
)
# modules whose tests start a foxglove-sdk server: a test process that ran one hangs in
# mutmut's forked children (the SDK's runtime does not survive fork: every mutant a timeout),
# so each mutant runs in a fresh test process of its own (seconds of imports each: sample them)
declare -A FRESH=(
  # issue 25, new modules (mutd)
  [view/server]=1
  # (view/live: fifth session (m5d), its row runs no server any more: forked; cli/view: m5f,
  # its tests in process with stand-ins for the server)
  # issue 25, fifth session (m5d)
  [view/subprotocol_front]=1
)
ORDER=(core/outputs core/matrices core/modal core/drive core/parameters core/typed_settings
       conveying/track
       conveying/fixed_step dynamics/waveforms
       sensing/lockin control/closed_loop dynamics/periodic plant/virtual_feeder
       conveying/solver dynamics/time_domain control/controller control/search
       control/amplitude_loop control/tracker control/load_estimator control/inputs
       control/states control/supervision
       sensing/stream_lockin control/voltage_drive plant/virtual_supply control/track_drive
       plant/raw_link sensing/stream_health sensing/pairing plant/station_feeder
       station/track_control station/feed station/simulation station/settings
       electromagnet/coil electromagnet/steady_state electromagnet/transient
       measurement/frf_estimation measurement/modal_fit measurement/identification measurement/readers
       measurement/records
       studies/distributions studies/sampling studies/evaluation studies/montecarlo
       studies/sobol studies/spec studies/reports studies/retune studies/execution
       batch/arrays batch/kernel batch/chunk_solver batch/feed batch/predict
       # issue 25, new modules (mutb)
       assembly/oee assembly/machine assembly/feeders assembly/orientation assembly/shift
       assembly/assembly_file files/measured_data files/measured_reader files/params_writer
       files/config_files files/rcl_yaml files/bags service/checks service/feeder_service
       control/supply_check control/settings control/output control/model_terms conveying/maps
       # issue 25, new modules (mutc)
       analysis/calibration analysis/tuning analysis/feed_tuning analysis/voltage_tuning
       analysis/validation analysis/sweep analysis/local_sensitivity analysis/design_studies
       analysis/comparison analysis/impact analysis/inertance analysis/quantities
       # issue 25, new modules (muta)
       bowl/reduction bowl/fe bowl/geometry bowl/modes bowl/mesh bowl/results bowl/recovery
       bowl/build bowl/cache core/coupling core/response model_bowl batch/flexible model
       core/status core/monitoring core/node_settings core/old_spellings
       # issue 25, new modules (mutd)
       view/snapshot view/channels view/schemas view/line_file view/feeder_run view/operator
       view/topic_feeder view/server view/live view/layout view/line_runner view/page_server
       cli/common cli/bowl cli/supply cli/station cli/assembly cli/view
       # issue 25, new modules (mue)
       cli/main cli/core_commands cli/simulate cli/identify cli/convey cli/analysis_commands
       cli/tolerance_commands cli/tune_feed
       # issue 25, new modules (mub)
       analysis/bowl_fit measurement/bowl_modes
       # issue 25, fifth session (m5d)
       view/subprotocol_front)

if [ "${1:-}" = "--list" ]; then
  for m in "${ORDER[@]}"; do echo "$m: ${TESTS[$m]}${SELECT[$m]:+ -k '${SELECT[$m]}'}"; done
  exit 0
fi
modules=("$@")
[ ${#modules[@]} -gt 0 ] || modules=("${ORDER[@]}")
for m in "${modules[@]}"; do
  if [ -z "${TESTS[$m]:-}" ]; then
    echo "mutation.sh: unknown module '$m' (see --list)" >&2
    exit 2
  fi
done

export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST PYTHONDONTWRITEBYTECODE=1
for m in "${modules[@]}"; do
  work="$root/.mutation/${m//\//_}"
  rm -rf "$work"
  mkdir -p "$work"
  (cd "$root" && git ls-files -z | xargs -0 cp --parents -t "$work")
  # mutmut runs, for each mutant, only the tests that called the mutated function in its
  # stats run; a session- or module-scoped model fixture is built in the first test that uses
  # it, so every later test would be left out (and the mutant "survive"). In the scratch copy
  # the cheap model fixtures are made function-scoped (not where a costly module fixture, the
  # closed loop's, depends on them) and not for the control modules the model fixtures never
  # call (a module fixture of theirs may depend on a model fixture).
  case "$m" in
    control/controller|control/search|control/amplitude_loop|control/tracker|\
    control/load_estimator|control/inputs|control/states|\
    sensing/stream_lockin|control/voltage_drive|plant/virtual_supply|\
    control/track_drive|plant/raw_link|sensing/stream_health|sensing/pairing|\
    plant/station_feeder|\
    core/typed_settings|station/track_control|electromagnet/*|measurement/*|studies/*|\
    control/supply_check|control/settings|control/output|control/model_terms) ;;
    # issue 25, new modules (mutc): the model fixtures call no analysis code (kept shared); the
    # sensitivity tests' `results` (0.05 s) is made function-scoped. test_feed_tuning.py's
    # `tuned` (2 s) and test_analysis_validation.py's `report` (4 s) stay module-scoped: a
    # mutant they reach is run against the first test using them only (a survivor may be a
    # kill the mapping missed: read them with that in mind)
    analysis/*) sed -i 's/^@pytest.fixture(scope="module")$/@pytest.fixture/' \
                  "$work/tests/test_analysis_sensitivity.py" ;;
    *) fixtures="bfv|bft|feeders|run"
       # the assembly tests read the example file and build its conveying tables in module
       # fixtures (feeders' own functions): function-scoped for feeders
       case "$m" in assembly/feeders) fixtures="$fixtures|example|tables" ;; esac
       "$venv/bin/python" - "$work/tests" "$fixtures" <<'PY'
import pathlib, re, sys
pattern = re.compile(r'@pytest\.fixture\(scope="(?:session|module)"\)\n(def (?:' + sys.argv[2] + r')\()')
for path in pathlib.Path(sys.argv[1]).glob("*.py"):
    text = path.read_text(encoding="utf-8")
    new = pattern.sub(r"@pytest.fixture\n\1", text)
    if new != text:
        path.write_text(new, encoding="utf-8")
PY
    ;;
  esac
  # issue 25, new modules (muta): the FE bowl's caches must not hand a mutant the unmutated
  # build nor keep a test that reads a cached bowl from being tied to the FE functions. The disk
  # cache's key is the bowl's parameters, the mesh and FORMAT_VERSION, not the code, and mutmut
  # forks every mutant from the process that ran the stats: in the scratch copy every test gets
  # a folder of its own (conftest's session folder, test_bowl_fe's shared_cache and
  # test_bowl_coupling's fe fixture made function-scoped) and model_bowl's in-process
  # lru_caches are cleared before each test.
  case "$m" in
    bowl/*|model_bowl|batch/flexible|core/coupling|core/response|model)
      "$venv/bin/python" - "$work/tests" <<'PY'
import pathlib, sys
tests = pathlib.Path(sys.argv[1])
edits = {
    "conftest.py": ('@pytest.fixture(autouse=True, scope="session")\ndef _bowl_cache_dir(',
                    '@pytest.fixture(autouse=True)\ndef _bowl_cache_dir('),
    "test_bowl_fe.py": ('@pytest.fixture(scope="module")\ndef shared_cache(',
                        '@pytest.fixture\ndef shared_cache('),
    "test_bowl_coupling.py": ('@pytest.fixture(scope="module")\ndef fe(', '@pytest.fixture\ndef fe('),
}
for name, (old, new) in edits.items():
    path = tests / name
    text = path.read_text(encoding="utf-8")
    if old not in text:
        sys.exit(f"mutation.sh: {name} no longer holds {old!r}: update the scratch rewrite")
    path.write_text(text.replace(old, new), encoding="utf-8")
with open(tests / "conftest.py", "a", encoding="utf-8") as stream:
    stream.write("""

@pytest.fixture(autouse=True)
def _no_bowl_in_memory():
    \"\"\"mutation.sh: model_bowl's reduced bowls are not kept from one test to the next.\"\"\"
    import feeder_model.model_bowl as model_bowl
    for name in ("_reduced", "_full"):
        getattr(getattr(model_bowl, name), "cache_clear", lambda: None)()
    yield
""")
PY
      ;;
  esac
  {
    echo
    echo "[mutmut]"
    echo "source_paths = feeder_model/"
    echo "only_mutate = feeder_model/$m.py"
    # a mutant gets (its tests' CPU time + 1 s) x 8 of CPU time before it counts as a timeout
    # (mutmut's default x 30 spent minutes on every endless loop a mutant makes)
    # (MUTATION_TIMEOUT_MULTIPLIER: mutmut 3.10 also stops a mutant after half that CPU limit
    # of wall time, which a nice-19 run on a loaded machine reaches without any endless loop:
    # re-run such "timeouts" by name with a larger multiplier before counting them as caught)
    echo "timeout_multiplier = ${MUTATION_TIMEOUT_MULTIPLIER:-4.0}"
    # and mutmut 3.10 also stops a child after half that limit of WALL time: (t + 1) x 4 s, 4 s
    # for a test of milliseconds, which a loaded machine exceeds (the view's first runs: 40 of
    # 300 "timeouts" that each failed in 2 s of a fresh process). MUTATION_TIMEOUT_CONSTANT
    # (s, mutmut's timeout_constant, default 1) widens it: 10 gives (t + 10) x 4 s, 40 s.
    if [ -n "${MUTATION_TIMEOUT_CONSTANT:-}" ]; then
      echo "timeout_constant = $MUTATION_TIMEOUT_CONSTANT"
    fi
    # the scratch copy sits in the repository: a commit made while it runs must not make a
    # later mutmut call of this module forget its stats
    echo "use_git_change_detection = false"
    echo "pytest_add_cli_args_test_selection ="
    for t in ${TESTS[$m]}; do echo "    $t"; done
    if [ -n "${SELECT[$m]:-}" ]; then echo "    -k"; echo "    ${SELECT[$m]}"; fi
    echo "pytest_add_cli_args ="
    echo "    -p"
    echo "    no:cacheprovider"
    echo "    -q"
  } >> "$work/setup.cfg"
  echo "== $m (tests: ${TESTS[$m]})" >&2
  names=()
  fresh=${FRESH[$m]:-${MUTATION_FRESH:-}}
  if { [ -n "$sample" ] && [ -z "$names_file" ]; } || [ -n "$fresh" ]; then
    # generate the mutants and the stats (a filter that matches none stops mutmut there), list
    # them, draw the sample, and start again from nothing (a second call on the same mutants/
    # loses the stats' test mapping in mutmut 3.10: every mutant then reads "no tests")
    (cd "$work" && PATH="$venv/bin:$PATH" mutmut run --max-children "$children" \
       "mutation.sh-generate-only" >"$work/generate.log" 2>&1) || true
    (cd "$work" && PATH="$venv/bin:$PATH" mutmut results --all true > "$work/all.txt" 2>&1) || true
    mapfile -t names < <("$venv/bin/python" - "$work/all.txt" "${sample:-0}" "$seed" <<'PY'
import random, sys
names = sorted(line.split(":", 1)[0].strip() for line in open(sys.argv[1], encoding="utf-8")
               if "__mutmut_" in line)
if not names:
    sys.exit("mutation.sh: no mutants generated, see generate.log")
size = int(sys.argv[2]) or len(names)
for name in sorted(random.Random(int(sys.argv[3])).sample(names, min(size, len(names)))):
    print(name)
PY
)
    [ -n "$fresh" ] || rm -rf "$work/mutants"
    [ -n "$names_file" ] || echo "$m: a sample of ${#names[@]} mutants (seed $seed)" >&2
  fi
  if [ -n "$names_file" ]; then
    mapfile -t names < <(grep -o "[A-Za-z0-9_.ǁ]*__mutmut_[0-9]*" "$names_file" | sort -u)
    echo "$m: the ${#names[@]} mutants of $names_file" >&2
  fi
  if [ -n "$fresh" ]; then
    # one fresh test process per mutant (MUTANT_UNDER_TEST selects it in mutmut's trampoline),
    # not mutmut's forked children: see FRESH. pytest's status 1 is a kill, 0 a survivor.
    select_args=()
    [ -z "${SELECT[$m]:-}" ] || select_args=(-k "${SELECT[$m]}")
    declare -A status_of=()
    for name in "${names[@]}"; do
      rc=0
      (cd "$work/mutants" && MUTANT_UNDER_TEST="$name" timeout 600 "$venv/bin/python" -m pytest \
         -x -q -p no:cacheprovider ${TESTS[$m]} "${select_args[@]}" >"$work/last.log" 2>&1) || rc=$?
      case $rc in 0) s=survived ;; 1) s=killed ;; 124) s=timeout ;; *) s="crash ($rc)" ;; esac
      status_of[$name]=$s
      echo "    $name: $s" >&2
    done
    while IFS= read -r line; do
      n=$(echo "$line" | sed 's/:.*//; s/^ *//')
      [[ "$line" == *__mutmut_* ]] || continue
      echo "    $n: ${status_of[$n]:-not checked}"
    done < "$work/all.txt" > "$work/results.txt"
  else
    (cd "$work" && PATH="$venv/bin:$PATH" mutmut run --max-children "$children" "${names[@]}" \
       >"$work/run.log" 2>&1) \
      || { echo "mutation.sh: mutmut failed on $m, see $work/run.log" >&2; tail -20 "$work/run.log" >&2;
           exit 1; }
    (cd "$work" && PATH="$venv/bin:$PATH" mutmut results --all true > "$work/results.txt" 2>&1 || true)
  fi
  "$venv/bin/python" - "$m" "$work/results.txt" "$names_file" <<'EOF'
import collections, math, sys
module, path, named = sys.argv[1], sys.argv[2], sys.argv[3]
counts = collections.Counter()
for line in open(path, encoding="utf-8"):
    if ":" in line and "__mutmut_" in line:
        counts[line.rsplit(":", 1)[1].strip()] += 1
generated = sum(counts.values())
unchecked = counts.pop("not checked", 0)  # outside the sample
total = sum(counts.values())
killed = counts["killed"]
survived = counts["survived"]
timeout = counts["timeout"]
other = total - killed - survived - timeout
score = 100.0 * (killed + timeout) / total if total else float("nan")
line = (f"{module}: {total} mutants, {killed} killed, {survived} survived, {timeout} timeout, "
        f"{other} other -> {score:.1f} %")
if named:
    line += f" (the mutants named in {named})"
elif unchecked and total:
    # Wilson score interval of the killed fraction (95 %, z = 1.96) of a random sample
    z, n, p = 1.96, total, (killed + timeout) / total
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    line += (f" (a random sample of {total} of {generated}: 95 % interval "
             f"{100 * (centre - half):.1f}-{100 * (centre + half):.1f} %)")
print(line)
EOF
done

