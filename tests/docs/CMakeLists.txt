# The executable documentation: every ```console and ```sh example of README.md and docs/*.md
# run against this build's fms and vclc, one CTest entry per doc (DocExamples/Docs.Run/NAME);
# the format and the masking rule are README.md's "Examples in the docs run". DocHarness.*
# proves on fixtures/ that the harness passes what matches and fails what does not; DocUsage.*
# checks every ```usage synopsis against the generated --help of its command.
if(EXISTS ${PROJECT_SOURCE_DIR}/runtime/host/CMakeLists.txt)
  fms_add_test(docs_test SOURCES docs_test.cpp harness_test.cpp doc_examples.cpp repl_session.cpp
               LIBS fms_console)
  add_dependencies(docs_test fms vclc)
  target_compile_definitions(docs_test PRIVATE FMS_EXE="$<TARGET_FILE:fms>"
                                               VCLC_EXE="$<TARGET_FILE:vclc>")
endif()
