# SPDX-License-Identifier: MIT
# CTest entries running the `dualmotor` CLI: exit codes and messages for good and bad input.
set(_cli $<TARGET_FILE:dualmotor_cli>)
function(dualmotor_cli_test name regex)
  add_test(NAME cli:${name} COMMAND ${_cli} ${ARGN})
  set_tests_properties(cli:${name} PROPERTIES LABELS "cli" PASS_REGULAR_EXPRESSION "${regex}")
endfunction()
function(dualmotor_cli_fails name regex)
  # The command must fail (non-zero exit) AND print the expected message.
  add_test(NAME cli:${name}
           COMMAND ${CMAKE_COMMAND} -DCMD=${_cli} "-DARGS=${ARGN}" "-DREGEX=${regex}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_expect_failure.cmake)
  set_tests_properties(cli:${name} PROPERTIES LABELS "cli")
endfunction()

dualmotor_cli_test(capabilities "HF \\(brake closed\\)" capabilities)
dualmotor_cli_test(capabilities_json "\"hs\"" capabilities --json)
dualmotor_cli_test(scenarios "get_up_and_go.*\n.*sit_to_stand" scenarios)
dualmotor_cli_test(identify "b = .*c = .*d = " identify)
dualmotor_cli_test(trial_sit_to_stand "Assistance \\(load cell" trial --scenario sit_to_stand)
dualmotor_cli_test(trial_json "\"mode_time\"" trial --scenario stand_to_sit --json)
dualmotor_cli_test(trial_file "Trial \"walking\""
                   trial --scenario ${PROJECT_SOURCE_DIR}/examples/scenarios/walking.json)
dualmotor_cli_fails(unknown_scenario "unknown scenario \"nope\"" trial --scenario nope)
dualmotor_cli_fails(unreadable_file "cannot open the scenario file" trial --scenario /nonexistent/s.json)
dualmotor_cli_fails(bad_algorithm "--algorithm zz is not a force controller" trial --algorithm zz)
dualmotor_cli_fails(bad_mass "--mass: Value 5 not in range" trial --mass 5)
dualmotor_cli_fails(bad_participants "--participants must be in" fidelity --participants 0)
dualmotor_cli_fails(no_subcommand "A subcommand is required")
dualmotor_cli_fails(bad_scenario_file "phases\\[0\\].duration = -2 is outside the valid range"
                    trial --scenario ${CMAKE_CURRENT_SOURCE_DIR}/testdata/bad_duration.json)

# Robot description files (--robot): the second robot runs the trial, the fall and fidelity tables.
set(_robots ${PROJECT_SOURCE_DIR}/robots)
dualmotor_cli_test(robot_capabilities "alt_333_16.*\n(.*\n)*ratio R \\[-\\] +333 +16"
                   capabilities --robot ${_robots}/alt_333_16.json)
dualmotor_cli_test(robot_prototype_file "Capabilities of \"prototype\""
                   capabilities --robot ${_robots}/prototype.json)
dualmotor_cli_test(robot_trial "Trial \"complete_trial\" on the simulated alt_333_16"
                   trial --robot ${_robots}/alt_333_16.json)
dualmotor_cli_test(robot_fall "113 1 m/s\\^2" fall --robot ${_robots}/alt_333_16.json)
dualmotor_cli_test(robot_fidelity "b\\+c\\+e combined"
                   fidelity --robot ${_robots}/alt_333_16.json --participants 1 --walk 1)
dualmotor_cli_test(robot_identify "simulated alt_333_16" identify --robot ${_robots}/alt_333_16.json)
dualmotor_cli_fails(robot_unreadable "cannot open the robot file"
                    trial --robot /nonexistent/robot.json)
dualmotor_cli_fails(robot_bad "lift.actuator.R1 = -333 is outside the valid range"
                    capabilities --robot ${_robots}/testdata/bad_r1.json)
