cmake_minimum_required(VERSION 3.22)
project(fms VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(FMS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FMS_WERROR "Treat warnings in our own code as errors" ON)
option(FMS_BENCH "Build the benchmarks under bench/" ON)
option(FMS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(FMS_TESTS "Build the test suite" ON)

if(FMS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(FMS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FMS_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  # Coverage for libFuzzer everywhere; the fuzz targets themselves link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings apply to our targets only; generated ANTLR code is built without them.
function(fms_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Woverloaded-virtual)
  # GCC 12 at -O3 reports false -Wrestrict/-Wstringop-overflow inside libstdc++'s own string and
  # vector code (GCC bugs 105329, 106199); they point at no line of ours.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12)
    target_compile_options(${target} PRIVATE -Wno-restrict -Wno-stringop-overflow)
  endif()
  # GCC documents that -fsanitize=address makes -Wmaybe-uninitialized report false positives
  # (here inside libstdc++'s std::regex); the plain build keeps the warning.
  if(FMS_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(FMS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Layers the build enforces. Every library's headers are included as "part/header.h" from one
# root, but each library gets a root of its own, staged in the build tree as symbolic links:
# its consumers see only the headers it names PUBLIC; its own sources (and its unit tests, via
# fms_internals) also see the rest of its folder. A file that includes a header of a library it
# does not link, or a private header of one it does, fails to compile ("No such file").
# fms_headers(target PART part PUBLIC a.h b.h [SKIP regex...] [ONLY a.h ...]): the headers of
# the current folder and below, except those matching SKIP (sub-folders or files that belong to
# another library of the folder), or only those listed in ONLY.
function(fms_headers target)
  cmake_parse_arguments(H "" "PART" "PUBLIC;SKIP;ONLY" ${ARGN})
  set(H_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  set(public_root ${CMAKE_BINARY_DIR}/include/${target})
  set(private_root ${CMAKE_BINARY_DIR}/include-private/${target})
  file(REMOVE_RECURSE ${public_root} ${private_root})
  if(H_ONLY)
    set(all_headers ${H_ONLY})
  else()
    file(GLOB_RECURSE all_headers CONFIGURE_DEPENDS RELATIVE ${H_DIR} ${H_DIR}/*.h ${H_DIR}/*.def)
  endif()
  foreach(skip IN LISTS H_SKIP)
    list(FILTER all_headers EXCLUDE REGEX "^${skip}")
  endforeach()
  foreach(header IN LISTS all_headers)
    if(header IN_LIST H_PUBLIC)
      set(root ${public_root})
    else()
      set(root ${private_root})
    endif()
    get_filename_component(sub ${H_PART}/${header} DIRECTORY)
    file(MAKE_DIRECTORY ${root}/${sub})
    file(CREATE_LINK ${H_DIR}/${header} ${root}/${H_PART}/${header} SYMBOLIC)
  endforeach()
  foreach(header IN LISTS H_PUBLIC)
    if(NOT header IN_LIST all_headers)
      message(FATAL_ERROR "fms_headers(${target}): no header ${H_DIR}/${header}")
    endif()
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${public_root})
  else()
    file(MAKE_DIRECTORY ${public_root} ${private_root})
    target_include_directories(${target} PUBLIC ${public_root} PRIVATE ${private_root})
  endif()
endfunction()

# fms_internals(target lib...): target (a unit test of lib, or code compiled from lib's
# sources) may include lib's private headers too.
function(fms_internals target)
  foreach(lib IN LISTS ARGN)
    target_include_directories(${target} PRIVATE ${CMAKE_BINARY_DIR}/include-private/${lib})
  endforeach()
endfunction()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(antlr4-runtime 4.9 REQUIRED)
find_program(ANTLR4_TOOL antlr4 REQUIRED)
# CLI11 (header-only; Debian's libcli11-dev ships its config under /usr/share/cmake/CLI11).
find_package(CLI11 CONFIG QUIET)
if(NOT TARGET CLI11::CLI11)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

# The ANTLR runtime's headers carry warnings we do not own: include them as system headers.
add_library(antlr4_runtime_sys INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # clang rejects the 4.9 umbrella header: misc/InterpreterDataReader.h default-constructs a
  # dfa::Vocabulary whose const members delete that constructor (GCC never instantiates it).
  # Nothing here reads interpreter data, so clang builds get the umbrella header without it.
  file(READ ${ANTLR4_INCLUDE_DIR}/antlr4-runtime.h antlr4_umbrella)
  string(REPLACE "#include \"misc/InterpreterDataReader.h\"" "" antlr4_umbrella "${antlr4_umbrella}")
  file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/antlr4-clang/antlr4-runtime.h CONTENT "${antlr4_umbrella}")
  target_include_directories(antlr4_runtime_sys SYSTEM INTERFACE ${CMAKE_BINARY_DIR}/antlr4-clang)
endif()
target_include_directories(antlr4_runtime_sys SYSTEM INTERFACE ${ANTLR4_INCLUDE_DIR})
target_link_libraries(antlr4_runtime_sys INTERFACE antlr4_shared)

add_subdirectory(grammar)
add_subdirectory(runtime)
add_subdirectory(compiler)

if(FMS_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(FMS_BENCH)
  add_subdirectory(bench)
endif()
