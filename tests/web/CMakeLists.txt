# browser tests: the dashboard in Debian's headless Chromium, driven by
# playwright-core (npm), against the real haptic-server on an ephemeral loopback port.
# scripts/install-deps.sh installs chromium, runs npm ci and copies uPlot into
# web/vendor/. The test bounds itself to 170 s and prints "N passed, N failed".
find_program(NODE_EXECUTABLE NAMES node nodejs)
if(NOT NODE_EXECUTABLE)
  message(WARNING "node not found: the browser test (web_dashboard) is not registered; run scripts/install-deps.sh")
elseif(NOT TARGET haptic-server)
  message(WARNING "no haptic-server target: the browser test (web_dashboard) is not registered")
else()
  add_test(NAME web_dashboard
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.test.mjs $<TARGET_FILE:haptic-server> ${PROJECT_SOURCE_DIR}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(web_dashboard PROPERTIES TIMEOUT 200 LABELS web)
endif()

# browser_test(NAME FILE TIMEOUT): `node FILE <haptic-server> <repo root>`, labelled web.
function(browser_test name file timeout)
  if(NODE_EXECUTABLE AND TARGET haptic-server)
    add_test(NAME ${name}
             COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${file} $<TARGET_FILE:haptic-server> ${PROJECT_SOURCE_DIR}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS web)
  endif()
endfunction()

# The effective configuration in the dashboard: shown complete, "Apply" sends only edits.
browser_test(web_effective_config effective_config.test.mjs 150)

# Re-identification through the dashboard: gel, then steel, sponge and the memorized
# network applied to the running default experiment, scored on the k_nn the page shows.
browser_test(web_reidentify reidentify.test.mjs 180)

# The sweeps page: a sweep job from the page, its table and chart against the job's
# result, bad grids refused next to their field, cancel, ?job=ID.
browser_test(web_sweeps sweeps.test.mjs 150)

# The paper's figures: the Paper view through a reproduction job (paper.test.mjs), and
# the offline report.html of `hapticsim reproduce --figures` from file:// with no
# network (paper_report.test.mjs). Screenshots of each figure go to the build dir.
if(NODE_EXECUTABLE AND TARGET haptic-server AND TARGET hapticsim)
  add_test(NAME web_paper
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/paper.test.mjs $<TARGET_FILE:haptic-server>
                   $<TARGET_FILE:hapticsim> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(web_paper PROPERTIES TIMEOUT 200 LABELS web)
  add_test(NAME web_paper_report
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/paper_report.test.mjs $<TARGET_FILE:hapticsim>
                   ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(web_paper_report PROPERTIES TIMEOUT 180 LABELS web)
endif()
