# One static core library, linked by the Python module and by the C++ tests.
# Sources are globbed so that each stage is one .h/.cpp pair with no list to edit.
file(GLOB LIGHT_TRANSFER_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/detail/*.cpp)
# Embree 3 (Debian libembree-dev) casts the SDF rays; a shared library grafted into the wheel.
find_package(embree 3 REQUIRED)
add_library(light_transfer_core STATIC ${LIGHT_TRANSFER_CORE_SOURCES})
target_include_directories(light_transfer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(light_transfer_core PUBLIC
  LIGHT_TRANSFER_VERSION="${PROJECT_VERSION}"
  CGAL_DISABLE_ROUNDING_MATH_CHECK  # valgrind and some CPUs trip CGAL's rounding probe
)
target_link_libraries(light_transfer_core PUBLIC Eigen3::Eigen CGAL::CGAL OpenVDB::openvdb TBB::tbb
                                                 Boost::boost embree)

file(GLOB LIGHT_TRANSFER_BIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*.cpp)
pybind11_add_module(_native MODULE ${LIGHT_TRANSFER_BIND_SOURCES})
target_link_libraries(_native PRIVATE light_transfer_core)

# The package must be complete in place: copy the module next to the Python sources.
set(LIGHT_TRANSFER_PACKAGE_DIR ${PROJECT_SOURCE_DIR}/addon/light_transfer)
add_custom_command(TARGET _native POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:_native> ${LIGHT_TRANSFER_PACKAGE_DIR}/
  COMMENT "Copying _native into addon/light_transfer/")
