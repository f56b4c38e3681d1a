# The console: golden transcripts of scripted sessions, in-process and over the link to
# `fms serve`; the server with the real vehicle host behind it; the REPL under a terminal.
if(EXISTS ${PROJECT_SOURCE_DIR}/runtime/host/CMakeLists.txt)
  add_test(NAME console_golden
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/golden_test.sh $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR})
  set_tests_properties(console_golden PROPERTIES TIMEOUT 900)
  fms_add_test(console_test SOURCES serve_test.cpp pty_test.cpp ops_test.cpp commands_test.cpp LIBS fms_console fms_link fms_peg_flight CLI11::CLI11 util)
  add_dependencies(console_test fms)
  target_compile_definitions(console_test PRIVATE FMS_EXE="$<TARGET_FILE:fms>")
  # The verdict in the console's status, on missions flown on the real vehicle host.
  fms_add_test(console_verdict_test SOURCES verdict_test.cpp LIBS fms_console)
  # peg start's files: read by the console, sent as contents; a server path is refused unopened.
  fms_add_test(console_files_test SOURCES peg_files_test.cpp LIBS fms_console fms_peg_script)
  # docs/link.md's requests and replies, sent to a real server and compared (the docs' shell
  # examples, the operator guide's console sessions among them, run in tests/docs/).
  fms_add_test(console_doc_test SOURCES link_doc_test.cpp LIBS fms_console fms_link)
endif()
