# The model's sources are compiled into the test itself with EIGEN_RUNTIME_NO_MALLOC, so that the
# no-allocation check also covers the library code, not only what the test inlines; -UNDEBUG
# keeps Eigen's allocation assertion alive in release-type builds.
fms_add_test(model_test SOURCES model_test.cpp ${PROJECT_SOURCE_DIR}/runtime/model/model.cpp
             LIBS Eigen3::Eigen fms_result)
fms_internals(model_test fms_model)
target_include_directories(model_test PRIVATE ${CMAKE_BINARY_DIR}/include/fms_model)
target_compile_definitions(model_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(model_test PRIVATE -UNDEBUG)
