# The layers the build enforces (ARCHITECTURE.md: a layer reaching past the one below fails to
# build). Each probe is one include, compiled on demand with exactly the include directories
# that a source file of `library` gets (its own headers, public and private, and the public
# headers of what it links). A violation probe passes when the compiler refuses the include
# because the header is not there for it; the control probes show that the same set-up builds
# a legal include, so a probe cannot pass for an unrelated reason.
# fms_layering_probe(name library header [LEGAL] [USER]): USER compiles as code that links the
# library (sees what it exports) rather than as one of its sources.
function(fms_layering_probe name library header)
  cmake_parse_arguments(P "LEGAL;USER" "" "" ${ARGN})
  set(source ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include \"${header}\"\n")
  add_library(${name} OBJECT EXCLUDE_FROM_ALL ${source})
  if(P_USER)
    target_link_libraries(${name} PRIVATE ${library})
  else()
    target_include_directories(${name} PRIVATE $<TARGET_PROPERTY:${library},INCLUDE_DIRECTORIES>)
  endif()
  add_test(NAME layering.${name}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ${name})
  set_tests_properties(layering.${name} PROPERTIES RESOURCE_LOCK layering_probes TIMEOUT 120)
  if(NOT P_LEGAL)
    string(REPLACE "." "\\." pattern "${header}: No such file or directory")
    set_tests_properties(layering.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${pattern}")
  endif()
endfunction()

# Legal: a library includes its own private headers and the public ones of what it links.
fms_layering_probe(flight_own_private fms_flight "flight/leg.h" LEGAL)
fms_layering_probe(vm_public_below fms_vm "flight/mode.h" LEGAL)
fms_layering_probe(host_public_below fms_host "vm/sequencer.h" LEGAL)
# The VM never calls the NMPC (or Ipopt): it sees only the tracker interface.
fms_layering_probe(vm_reaches_nmpc fms_vm "nmpc/nmpc.h")
# The compiler never knows about Lua.
fms_layering_probe(compiler_reaches_lua vcl_compiler "script/script_host.h")
# A library's internal headers are private: the host cannot reach into the flight modes.
fms_layering_probe(host_reaches_flight_internal fms_host "flight/leg.h")
fms_layering_probe(console_reaches_link_internal fms_console "link/payload.h")
fms_layering_probe(host_reaches_compiler_internal fms_host "compiler/envelope.h")
# One include style: a header by its bare name is not found, even by its own library.
fms_layering_probe(bare_name fms_vm "sequencer.h")
# What a library links privately stays private: the host's users do not see the NMPC.
fms_layering_probe(host_user_reaches_nmpc fms_host "nmpc/nmpc.h" USER)
fms_layering_probe(host_user_sees_host fms_host "host/host.h" USER LEGAL)
