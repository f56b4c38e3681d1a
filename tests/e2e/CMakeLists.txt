# End to end: the real fms binary flies the real missions with the NMPC and the model.
fms_add_test(e2e_fly_test SOURCES fly_test.cpp LIBS vcl_compiler fms_bytecode nlohmann_json::nlohmann_json)
add_dependencies(e2e_fly_test fms)
# The same flights driven in-process on the vehicle host.
fms_add_test(e2e_host_test SOURCES host_fly_test.cpp LIBS fms_report vcl_loader)
add_dependencies(e2e_host_test fms)
# `fms peg fly`: the pursuit-evasion game flown with the NMPC, on a small grid.
fms_add_test(e2e_peg_fly_test SOURCES peg_fly_test.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(e2e_peg_fly_test fms)
# One loader for every door: the table of files through vclc, fms fly and the console's load.
fms_add_test(e2e_loader_test SOURCES one_loader_test.cpp LIBS fms_console fms_link fms_host)
add_dependencies(e2e_loader_test fms vclc)
target_compile_definitions(e2e_loader_test PRIVATE VCLC_PATH="$<TARGET_FILE:vclc>" FMS_PATH="$<TARGET_FILE:fms>")
# `fms fly --svg --geojson --kml` on an imported plan with a home of its own.
fms_add_test(e2e_export_test SOURCES export_test.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(e2e_export_test fms)
# Corners that fit: the lawn-mower survey and generated missions flown with the NMPC, and
# `fms plan`.
fms_add_test(e2e_corners_test SOURCES corners_test.cpp LIBS fms_bytecode fms_profile Eigen3::Eigen nlohmann_json::nlohmann_json)
add_dependencies(e2e_corners_test fms vclc)
