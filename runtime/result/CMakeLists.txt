# fms_result: the one result type for fallible calls across the libraries (header only).
add_library(fms_result INTERFACE)
fms_headers(fms_result PART result PUBLIC result.h)
