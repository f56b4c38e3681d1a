# fms_model: the helicopter model (eq. 1-4), trim and exact Jacobians.
add_library(fms_model model.cpp)
fms_warnings(fms_model)
# Headers are included as "model/model.h" from the runtime root.
fms_headers(fms_model PART model PUBLIC model.h params.h)
target_link_libraries(fms_model PUBLIC Eigen3::Eigen fms_result)
