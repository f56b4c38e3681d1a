# The station's page in a real browser (docs/station.md, "The page"): Debian's headless
# chromium driven by puppeteer-core (package.json here, installed by scripts/install-deps.sh or
# by run_browser_test.sh). No skip: a chromium that cannot start fails the test.
add_test(NAME station_browser
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_browser_test.sh station_test.mjs
                 $<TARGET_FILE:fms> ${PROJECT_SOURCE_DIR}/missions ${CMAKE_BINARY_DIR})
set_tests_properties(station_browser PROPERTIES TIMEOUT 420 LABELS e2e)
# The page's frame time with 8 vehicles flying and the status at 10 Hz (issue 28, "Speed"):
# alone, so the other tests' solvers do not take the two cores from the browser.
add_test(NAME station_frame_time
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_browser_test.sh frame_time.mjs
                 $<TARGET_FILE:fms> 20)
set_tests_properties(station_frame_time PROPERTIES TIMEOUT 300 LABELS "e2e;perf" RUN_SERIAL TRUE)
