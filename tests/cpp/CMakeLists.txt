find_package(GTest REQUIRED)
include(GoogleTest)

# One helper makes every test executable, so options and discovery stay the same for all.
function(cffdi_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE cffdi::core cffdi_options GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

cffdi_add_test(test_geometry)
cffdi_add_test(test_camera)
cffdi_add_test(test_dynamics)
cffdi_add_test(test_control)
