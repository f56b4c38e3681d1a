# The fms tool's own behaviour: every subcommand answers --help; policy check's kind detection;
# --json on standard output on failure too; progress lines only on a terminal; "-" is standard
# output for every output option.
add_test(NAME fms_help COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/help_test.sh $<TARGET_FILE:fms>)
add_test(NAME fms_policy_kind
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/policy_kind_test.sh $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR})
add_test(NAME fms_link_options
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/link_options_test.sh $<TARGET_FILE:fms>)
add_test(NAME fms_json
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/json_test.sh $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:vclc>)
add_test(NAME fms_progress COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/progress_test.sh $<TARGET_FILE:fms>)
add_test(NAME fms_dash_output
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/dash_output_test.sh $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR})
