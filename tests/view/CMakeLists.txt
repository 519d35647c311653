# mocap-view (view/): its command line, and its page in Debian's headless Chromium (label browser),
# on a small real protocol A model and a real mocapd run. The Node packages come from
# scripts/setup-debian.sh (npm ci in view/).
find_program(MOCAP_NODE node)
if(NOT MOCAP_NODE)
  message(WARNING "node not found: the view tests fail until scripts/setup-debian.sh installs nodejs")
  set(MOCAP_NODE node)
endif()
set(view_dir "${PROJECT_SOURCE_DIR}/view")
set(view_fixture "${CMAKE_CURRENT_BINARY_DIR}/fixture")

add_test(NAME view.fixture
  COMMAND bash "${view_dir}/test/make_fixture.sh" "$<TARGET_FILE:mocap-train>" "$<TARGET_FILE:mocap-sim>"
          "$<TARGET_FILE:mocapd>" "${MOCAP_DATA_DIR}" "${view_fixture}")
set_tests_properties(view.fixture PROPERTIES FIXTURES_SETUP view_fixture LABELS "view;browser")

add_test(NAME view.command_line COMMAND "${MOCAP_NODE}" --test --test-reporter=spec "${view_dir}/test/cli.test.js")
add_test(NAME view.browser_page COMMAND "${MOCAP_NODE}" --test --test-reporter=spec "${view_dir}/test/browser.test.js")
set_tests_properties(view.command_line view.browser_page PROPERTIES
  FIXTURES_REQUIRED view_fixture
  ENVIRONMENT "MOCAP_VIEW_FIXTURE=${view_fixture};MOCAPD=$<TARGET_FILE:mocapd>"
  TIMEOUT 180)
set_tests_properties(view.command_line PROPERTIES LABELS "view")
set_tests_properties(view.browser_page PROPERTIES LABELS "view;browser")
