# The HTTP contract: the real armplan-server against openapi.yaml, and README.md's curl examples run
# against it. Python scripts (Debian's python3-yaml, python3-jsonschema; curl for the README); each
# exits 77 (skipped) when what it needs is absent. They start the server themselves on an ephemeral port.
if(TARGET armplan-server)
  add_test(NAME contract_http
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/http_contract_test.py
            --source-dir ${PROJECT_SOURCE_DIR} --server $<TARGET_FILE:armplan-server>)
  add_test(NAME contract_readme_curl
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_curl_test.py
            --source-dir ${PROJECT_SOURCE_DIR} --server $<TARGET_FILE:armplan-server>)
  # Load and abuse (issue #13): every kind of client at once for a bounded time, worker kills included.
  add_test(NAME contract_abuse
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/abuse_test.py
            --source-dir ${PROJECT_SOURCE_DIR} --server $<TARGET_FILE:armplan-server> --seconds 20)
  # openapi.yaml as Postman-family tools read it: Portman's collection with its contract tests, and
  # every inlined example planned, run by Newman (npm packages of tests/contract/portman).
  add_test(NAME contract_portman
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/portman_test.py
            --source-dir ${PROJECT_SOURCE_DIR} --server $<TARGET_FILE:armplan-server>)
  set_tests_properties(contract_http contract_readme_curl contract_abuse contract_portman
    PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
