# vcl_loader: the one mission loader of every door (vclc, fms fly, fms serve, the console and the
# link): a file's kind, then the compiler, the importer or the bytecode verifier and the gate.
# It sits below the host so that vclc, which links no host, calls the same function.
add_library(vcl_loader STATIC loader.cpp)
fms_warnings(vcl_loader)
fms_headers(vcl_loader PART compiler/loader PUBLIC loader.h)
target_link_libraries(vcl_loader PUBLIC vcl_compiler vcl_exchange fms_bytecode fms_profile Eigen3::Eigen
                                 PRIVATE fms_io)
