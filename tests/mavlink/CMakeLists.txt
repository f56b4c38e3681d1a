# fms serve --mavlink against node-mavlink, a MAVLink implementation written elsewhere
# (docs/mavlink.md, "Tested against"): run_peer_test.sh installs it if scripts/install-deps.sh
# has not, and skips (77) only when Node.js or the package cannot be had.
add_test(NAME mavlink_peer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_peer_test.sh $<TARGET_FILE:fms>
                 ${PROJECT_SOURCE_DIR}/missions/demo.vcl)
set_tests_properties(mavlink_peer PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS e2e)

# MAVLink 2 message signing (runtime/mavlink/signing.h, docs/mavlink.md "Signing").
fms_add_test(mavlink_signing_test SOURCES signing_test.cpp LIBS fms_mavlink)
# Signing against node-mavlink (signing_test.mjs, through run_peer_test.sh's install and skip):
# signed frames both ways; unsigned, foreign, altered, replayed and stale frames refused, counted.
add_test(NAME mavlink_signing COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_peer_test.sh $<TARGET_FILE:fms>)
set_tests_properties(mavlink_signing PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS e2e
                                                ENVIRONMENT FMS_NODE_TEST=signing_test.mjs)
