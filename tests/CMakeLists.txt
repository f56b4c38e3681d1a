include(GoogleTest)

# fms_add_test(NAME SOURCES a.cpp b.cpp LIBS lib1 lib2 [INTERNALS lib1]): one GoogleTest
# executable, tests registered with CTest individually; INTERNALS: libraries whose private
# headers the test may include (see fms_internals). FMS_SOURCE_DIR lets tests find missions/
# and golden files.
function(fms_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;INTERNALS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  fms_internals(${name} ${T_INTERNALS})
  fms_warnings(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  # tests/ itself: the shared doubles, "support/tracker_doubles.h".
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE FMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             FMS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# tests/ mirrors the source layout: every folder below with a CMakeLists.txt is added.
file(GLOB_RECURSE test_lists RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(FILTER test_lists EXCLUDE REGEX "node_modules/")  # npm packages of tests/mavlink
list(SORT test_lists)
foreach(list_file IN LISTS test_lists)
  get_filename_component(dir ${list_file} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
