fms_add_test(peg_test SOURCES map_test.cpp features_test.cpp game_test.cpp planner_test.cpp search_test.cpp
             LIBS fms_peg_script)
# PEGASUS across MPI ranks: 1 rank and 2 ranks (mpirun, loopback only) give the same bits.
find_program(FMS_MPIRUN NAMES mpirun mpiexec)
if(FMS_MPIRUN)
  add_test(NAME peg_search_ranks
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ranks_test.sh $<TARGET_FILE:fms> ${FMS_MPIRUN})
  set_tests_properties(peg_search_ranks PROPERTIES TIMEOUT 600
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl=self,vader;OMPI_MCA_oob_tcp_if_include=lo;OMPI_MCA_btl_vader_single_copy_mechanism=none;OMPI_MCA_rmaps_base_oversubscribe=1")
endif()
add_test(NAME peg_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR})
# The game flown on the vehicle host, with the hover LQR as the tracker double.
if(TARGET fms_peg_flight)
  fms_add_test(peg_flight_test SOURCES flight_test.cpp LIBS fms_peg_flight fms_nmpc)
  # The flown game's picture, on a hand-made trace.
  fms_add_test(peg_flight_svg_test SOURCES flight_svg_test.cpp LIBS fms_peg_flight)
endif()
