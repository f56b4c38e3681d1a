fms_add_test(script_test SOURCES host_test.cpp abuse_test.cpp swap_test.cpp LIBS fms_script)
# The check tool end to end (exit codes and the FILE:LINE: message format).
add_test(NAME fms_policy_check
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/policy_check_test.sh $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR})
