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

# --robot on the virtual prototype and the campaign: the second robot runs through both (a short
# virtual-prototype run over the device protocols, a tiny campaign), and the robot is reported.
dualmotor_cli_test(robot_campaign "Fall-safety campaign on robot \"alt_333_16\": [0-9]+ runs"
                   campaign --robot ${_robots}/alt_333_16.json --samples 2 --normal-samples 1
                   --set falls,normal --threads 1 --quiet)
dualmotor_cli_test(robot_campaign_json "\"robot\": \"alt_333_16\""
                   campaign --robot ${_robots}/alt_333_16.json --samples 1 --set falls
                   --threads 1 --quiet --json)
dualmotor_cli_fails(robot_campaign_bad "lift.actuator.R1 = -333 is outside the valid range"
                    campaign --robot ${_robots}/testdata/bad_r1.json --samples 1)
if(TARGET dualmotor_hw)
  dualmotor_cli_test(robot_virtual_prototype
                     "Virtual prototype: \"fall\" on robot \"alt_333_16\", 3.00 s simulated"
                     virtual-prototype --robot ${_robots}/alt_333_16.json --scenario fall
                     --duration 3)
  dualmotor_cli_fails(robot_virtual_prototype_bad "cannot open the robot file"
                      virtual-prototype --robot /nonexistent/robot.json)
endif()

# Bad input (issue 13): each class gives a message naming the file and field and a non-zero
# exit code (2 for bad input), never an internal error or "wrote ...".
function(dualmotor_cli_exit name code regex)
  add_test(NAME cli:${name}
           COMMAND ${CMAKE_COMMAND} -DCMD=${_cli} "-DARGS=${ARGN}" "-DCODE=${code}"
                   "-DREGEX=${regex}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_expect_exit.cmake)
  set_tests_properties(cli:${name} PROPERTIES LABELS "cli")
endfunction()
set(_td ${CMAKE_CURRENT_SOURCE_DIR}/testdata)
dualmotor_cli_exit(json_number_overflow 2 "number_overflow.json: sim.duration is outside the double range"
                   trial --scenario ${_td}/number_overflow.json)
dualmotor_cli_exit(json_duplicate_key 2 "duplicate_key.json: name appears twice"
                   trial --scenario ${_td}/duplicate_key.json)
dualmotor_cli_exit(json_bad_enum 2 "bad_enum.json: phases\\[0\\].kind = \"teleport\" is not a phase kind"
                   trial --scenario ${_td}/bad_enum.json)
dualmotor_cli_exit(robot_number_overflow 2
                   "number_overflow.json: lift.actuator.R1 is outside the double range"
                   capabilities --robot ${_robots}/testdata/number_overflow.json)
dualmotor_cli_exit(robot_huge_brake 2
                   "huge_brake.json: lift.actuator.brake.max_torque = 1e\\+308 is outside the valid range"
                   capabilities --robot ${_robots}/testdata/huge_brake.json)
# Robot checksums (docs/robots.md "Checksum"): verified, refused when stale or missing, missing
# accepted only with --allow-unstamped (and a warning).
dualmotor_cli_test(robot_check "prototype.json: checksum 0x[0-9a-f]+ verified"
                   robot --check ${_robots}/prototype.json ${_robots}/alt_333_16.json
                   ${_robots}/prototype_nc_brakes.json)
dualmotor_cli_exit(robot_stale_checksum 2
                   "stale_checksum.json: checksum = \"0x[0-9a-f]+\" \\(found in the file\\) but expected \"0x[0-9a-f]+\""
                   capabilities --robot ${_robots}/testdata/stale_checksum.json)
dualmotor_cli_exit(robot_check_stale 2 "dualmotor robot --stamp .*stale_checksum.json"
                   robot --check ${_robots}/testdata/stale_checksum.json)
dualmotor_cli_exit(robot_unstamped 2 "unstamped.json: checksum is missing"
                   capabilities --robot ${_robots}/testdata/unstamped.json)
dualmotor_cli_test(robot_allow_unstamped "warning: .*unstamped.json: checksum is missing"
                   capabilities --robot ${_robots}/testdata/unstamped.json --allow-unstamped)
dualmotor_cli_exit(nan_mass nonzero "--mass: Value nan is not a finite number" trial --mass nan)
dualmotor_cli_exit(inf_walk nonzero "--walk: Value inf is not a finite number" fidelity --walk inf)
dualmotor_cli_exit(seed_overflow nonzero
                   "--seed: Value 99999999999999999999 does not fit a 64-bit integer"
                   trial --seed 99999999999999999999)
dualmotor_cli_exit(unwritable_out 2 "--out /proc/self: cannot write into the directory"
                   trial --scenario sit_to_stand --out /proc/self)
add_test(NAME cli:stdout_full
         COMMAND ${CMAKE_COMMAND} -DCMD=${_cli} "-DARGS=capabilities;--json" -DCODE=nonzero
                 "-DREGEX=cannot write to standard output" -DSTDOUT=/dev/full
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_expect_exit.cmake)
set_tests_properties(cli:stdout_full PROPERTIES LABELS "cli")
