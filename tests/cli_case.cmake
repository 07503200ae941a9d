# Process-level tests of `siloflow cases` and `siloflow man`: exit status and output.
set(SF_CASE_EXPECT sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_case_expect.sh)
function(sf_cli_case_test name status pattern)
  add_test(NAME cli_case_${name} COMMAND ${SF_CASE_EXPECT} ${status} ${pattern} ${SF_CLI} ${ARGN})
  set_tests_properties(cli_case_${name} PROPERTIES LABELS "fast")
endfunction()

sf_cli_case_test(list 0 "^continuum-2d +continuum +2 " cases)
sf_cli_case_test(list_discrete 0 "^discrete-2d-quick +discrete +2 " cases)
sf_cli_case_test(keys 0 "^orifice\\.D$" cases --keys)
sf_cli_case_test(keys_markdown 0 "^\\| `numerics\\.cells` \\| integer \\|" cases --keys --markdown)
sf_cli_case_test(show 0 "^D = 0\\.02$" cases --show discrete-2d)
sf_cli_case_test(show_set 0 "^cells = 128$" cases --show continuum-2d --set numerics.cells=128)
sf_cli_case_test(show_file 0 "^name = units-test$" cases --show ${CMAKE_CURRENT_SOURCE_DIR}/data/case/units.ini)
sf_cli_case_test(show_unknown 2 "no case file or built-in case named 'nope'" cases --show nope)
sf_cli_case_test(show_bad_key 2 "bad_key\\.ini:7: orifice\\.DD: unknown key \\(did you mean 'D'" cases --show ${CMAKE_CURRENT_SOURCE_DIR}/data/case/bad_key.ini)
sf_cli_case_test(show_bad_set 2 "--set orifice\\.DD=1: .*did you mean 'D'" cases --show continuum-2d --set orifice.DD=1)
sf_cli_case_test(show_invalid 2 "orifice\\.D = 3\\.95 m .*does not fit" cases --show continuum-2d --set orifice.D=3.95)
sf_cli_case_test(show_missing_arg 2 "needs a value" cases --show)
sf_cli_case_test(bad_option 2 "unknown option '--kyes' \\(did you mean '--keys'" cases --kyes)
sf_cli_case_test(help 0 "usage: siloflow cases" cases --help)
sf_cli_case_test(man 0 "^\\.TH SILOFLOW 1" man)
sf_cli_case_test(man_case_file 0 "^\\.SH CASE FILE$" man)
# The page renders without roff warnings (groff -ww); skipped when groff is missing.
add_test(NAME cli_case_man_renders
         COMMAND sh -c "command -v groff >/dev/null || exit 77; \"$1\" man > siloflow-test.1 && groff -man -Tutf8 -ww -z siloflow-test.1 2>&1 | tee groff.log && test ! -s groff.log" sh ${SF_CLI})
set_tests_properties(cli_case_man_renders PROPERTIES LABELS "fast" SKIP_RETURN_CODE 77)
# More --set options than run takes (256) is refused, not the rest dropped without a word.
add_test(NAME cli_run_too_many_sets
         COMMAND sh -c "rm -rf too_many_sets; set --; i=0; while [ $i -lt 257 ]; do set -- \"$@\" --set numerics.cells=16; i=$((i+1)); done; out=$(\"$0\" run continuum-2d-quick -o too_many_sets \"$@\" 2>&1); s=$?; echo \"$out\" | tail -3; test $s -eq 2 && echo \"$out\" | grep -q 'more than 256 --set'" ${SF_CLI})
set_tests_properties(cli_run_too_many_sets PROPERTIES LABELS "fast" TIMEOUT 60)

# A user's first hour: "did you mean" for a mistyped command, case or sweep name; 3D refused
# at validation until a 3D solver exists; a case file without a name is named after its file;
# `--threads 0` means what numerics.threads = 0 means; the man page's exit 130, ENVIRONMENT
# and EXAMPLES.
sf_cli_case_test(command_near_miss 2 "unknown command 'rnu'.*did you mean 'run'" rnu)
sf_cli_case_test(case_near_miss 2 "did you mean 'discrete-2d-quick'" cases --show discrete-2d-quik)
sf_cli_case_test(sweep_near_miss 2 "did you mean 'table1-quick'" sweep table1-quik)
sf_cli_case_test(dimension_3_refused 2 "model\\.dimension = 3: no 3D continuum solver exists yet" cases --show continuum-pseudo3d --set model.dimension=3)
sf_cli_case_test(unnamed_file_named_after_it 0 "^name = unnamed-silo$" cases --show ${CMAKE_CURRENT_SOURCE_DIR}/data/case/unnamed-silo.ini)
sf_cli_case_test(threads_0_is_all_cores 3 "with [0-9]+ thread\\(s\\)" run continuum-2d-quick -o cli_case_threads0 --force --threads 0 --set numerics.t_end=0.02)
sf_cli_case_test(man_exit_130 0 "^\\.B 130$" man)
sf_cli_case_test(man_environment 0 "^\\.B SILOFLOW_CACHE$" man)
sf_cli_case_test(man_examples 0 "^\\.SH EXAMPLES$" man)
