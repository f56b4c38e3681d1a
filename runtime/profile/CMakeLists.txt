# The vehicle profile (flight envelope) shared by the compiler's checks and the flight modes.
add_library(fms_profile STATIC vehicle_profile.cpp)
fms_warnings(fms_profile)
target_include_directories(fms_profile PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fms_profile PRIVATE nlohmann_json::nlohmann_json)
