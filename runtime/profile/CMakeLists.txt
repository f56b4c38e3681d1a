# The vehicle profile (flight envelope) shared by the compiler's checks and the flight modes.
add_library(fms_profile STATIC vehicle_profile.cpp)
fms_warnings(fms_profile)
fms_headers(fms_profile PART profile PUBLIC vehicle_profile.h)
target_link_libraries(fms_profile PUBLIC fms_result PRIVATE fms_io nlohmann_json::nlohmann_json)
