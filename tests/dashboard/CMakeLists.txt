# `kneecosim dashboard` (app/dashboard_command.h): label `browser` (headless Chromium driven by
# puppeteer-core against a live DDS run; skipped, exit 77, without /usr/bin/chromium or
# web/node_modules) and `multiprocess` (bad input). DDS domains 225-229 and 231 (Fast DDS's largest domain id is 232; 230 is the sweep test's).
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
# The page opened while a run steps, two runs at once, a slow browser (issue 19 item 6).
kneecosim_dashboard_test(browser_late 228 240 browser browser_late)
kneecosim_dashboard_test(browser_several 229 240 browser browser_several)
kneecosim_dashboard_test(browser_slow 231 400 browser browser_slow)
kneecosim_dashboard_test(bad_input 226 60 multiprocess bad_input)
kneecosim_dashboard_test(late 227 90 multiprocess late)
