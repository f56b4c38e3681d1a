# fms_link: the console-to-vehicle link (docs/link.md): frames authenticated with
# HMAC-SHA256 (OpenSSL libcrypto), the key file, JSON payloads, the TCP server and client.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
add_library(fms_link STATIC frame.cpp key.cpp payload.cpp server.cpp authority.cpp parties.cpp client.cpp)
fms_warnings(fms_link)
fms_headers(fms_link PART link PUBLIC client.h server.h key.h frame.h)
target_link_libraries(fms_link PUBLIC fms_result nlohmann_json::nlohmann_json Threads::Threads
                               PRIVATE OpenSSL::Crypto)
