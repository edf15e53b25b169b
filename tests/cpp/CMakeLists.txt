find_package(GTest REQUIRED)
file(GLOB LIGHT_TRANSFER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(light_transfer_tests ${LIGHT_TRANSFER_TEST_SOURCES})
target_link_libraries(light_transfer_tests PRIVATE light_transfer_core GTest::gtest_main)
# The CC0 test meshes live in the project (tests/data/SOURCES.md); no C++ test reads ../shared.
target_compile_definitions(light_transfer_tests PRIVATE
  LIGHT_TRANSFER_SHARED_DATA="${PROJECT_SOURCE_DIR}/tests/data"
  # Research-only meshes (Princeton) are read where the data folder is: see research_data_dir().
  LIGHT_TRANSFER_RESEARCH_DATA_BESIDE="${PROJECT_SOURCE_DIR}/../shared/data")
include(GoogleTest)
gtest_discover_tests(light_transfer_tests DISCOVERY_TIMEOUT 60)
