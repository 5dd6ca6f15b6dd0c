# Tests of armplan_plot (clients/plot): figures of real plans, read back as XML (tinyxml, which
# urdfdom brings) and compared with the plans they draw.
add_executable(plot_tests plot_test.cpp)
target_link_libraries(plot_tests PRIVATE armplan_plot armplan_test_support PkgConfig::URDFDOM GTest::gtest_main)
armplan_planning_executable(plot_tests)
armplan_warnings(plot_tests)
gtest_discover_tests(plot_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
