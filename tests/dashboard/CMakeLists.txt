# `kneecosim dashboard` (app/dashboard_command.h): label `browser` (headless Chromium driven by
# puppeteer-core against a live DDS run; skipped, exit 77, without /usr/bin/chromium or
# web/node_modules) and `multiprocess` (bad input). DDS domains 225-226 (Fast DDS's largest domain id is 232; 230 is the sweep test's).
set(KNEECOSIM_DASHBOARD_TEST ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_test.sh)

# kneecosim_dashboard_test(NAME DOMAIN TIMEOUT_S LABEL CASE)
function(kneecosim_dashboard_test name domain timeout label case)
  add_test(NAME dashboard.${name}
    COMMAND bash ${KNEECOSIM_DASHBOARD_TEST} $<TARGET_FILE_DIR:kneecosim>
            ${PROJECT_SOURCE_DIR}/scenarios ${PROJECT_SOURCE_DIR}/web ${PROJECT_BINARY_DIR}/web
            ${domain} ${case})
  set_tests_properties(dashboard.${name} PROPERTIES
    LABELS ${label} TIMEOUT ${timeout} SKIP_RETURN_CODE 77)
endfunction()

kneecosim_dashboard_test(browser 225 240 browser browser)
kneecosim_dashboard_test(bad_input 226 60 multiprocess bad_input)
kneecosim_dashboard_test(late 227 90 multiprocess late)
