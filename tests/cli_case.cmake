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
