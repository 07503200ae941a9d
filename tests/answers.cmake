# Stored answers (tests/answers/*.json): the quick built-in cases run with fixed overrides and
# their summary.json compared with the stored numbers (rtol 1e-9) and, per build tag, the
# exact final-state hash. A change of results updates the answers in its own commit that says
# why (`check_answer ... --record` prints the new values). docs/architecture.md, "Answers".
sf_add_test_exe(check_answer ${CMAKE_CURRENT_SOURCE_DIR}/answers/check_answer.c)
set(SF_BUILD_TAG "${CMAKE_C_COMPILER_ID}-${CMAKE_BUILD_TYPE}")
if(SF_SANITIZE)
  string(APPEND SF_BUILD_TAG "-sanitize")
endif()
file(GLOB SF_ANSWERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/answers/*.json)
foreach(answer IN LISTS SF_ANSWERS)
  get_filename_component(name ${answer} NAME_WE)
  add_test(NAME answers.${name}
           COMMAND check_answer ${SF_CLI} ${answer} ${CMAKE_CURRENT_BINARY_DIR}/answers_work/${name}
                   ${SF_BUILD_TAG})
  set_tests_properties(answers.${name} PROPERTIES LABELS "fast;answers")
endforeach()

# The checker itself: an answer whose Q is 0.1 % off must be reported as exactly two differing
# keys (Q_hb and mass_flow_rate). The perturbed answer stores hashes for some build tags only,
# so the count compared is 19 with a stored hash and 18 without (any other build tag).
add_test(NAME answers.detects_a_0.1_percent_change
         COMMAND check_answer ${SF_CLI} ${CMAKE_CURRENT_SOURCE_DIR}/data/answers/continuum-2d-quick-Q-plus-0.1-percent.json
                 ${CMAKE_CURRENT_BINARY_DIR}/answers_work/perturbed ${SF_BUILD_TAG})
set_tests_properties(answers.detects_a_0.1_percent_change PROPERTIES LABELS "fast;answers"
                     PASS_REGULAR_EXPRESSION "Q_hb: .*rtol.*\n.*: 1[89] compared, 2 differ")
