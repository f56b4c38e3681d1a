# fms_model: the helicopter model (eq. 1-4), trim and exact Jacobians.
add_library(fms_model model.cpp)
fms_warnings(fms_model)
# Headers are included as "model/model.h" from the runtime root.
target_include_directories(fms_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fms_model PUBLIC Eigen3::Eigen)
