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
if(OpenVDB_ROOT)  # the static OpenVDB's own dependency, which its find module leaves out
  target_link_libraries(light_transfer_core PUBLIC ZLIB::ZLIB)
endif()

file(GLOB LIGHT_TRANSFER_BIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*.cpp)
pybind11_add_module(_native MODULE ${LIGHT_TRANSFER_BIND_SOURCES})
target_link_libraries(_native PRIVATE light_transfer_core)
# Symbols of the static libraries linked in (OpenVDB, the core) stay local: `nm -D` on the
# module lists PyInit__native and undefined imports only (tests/install checks it).
target_link_options(_native PRIVATE "LINKER:--exclude-libs,ALL"
                    "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/python/exports.map")
set_property(TARGET _native APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/exports.map)

if(SKBUILD)
  # The wheel (pyproject.toml, scikit-build-core): package light_transfer_native, a name that
  # cannot collide with the add-on's; the add-on's _native_loader imports it first.
  set(LIGHT_TRANSFER_WHEEL_INIT ${CMAKE_CURRENT_BINARY_DIR}/light_transfer_native/__init__.py)
  file(WRITE ${LIGHT_TRANSFER_WHEEL_INIT}
       "\"\"\"Light Transfer's compiled core; the add-on imports it through _native_loader.\"\"\"\n")
  install(TARGETS _native LIBRARY DESTINATION light_transfer_native)
  install(FILES ${LIGHT_TRANSFER_WHEEL_INIT} DESTINATION light_transfer_native)
else()
  # The package must be complete in place: copy the module next to the Python sources.
  # (A checking build, e.g. ./run.sh's build-asan, puts it elsewhere so as not to replace it.)
  set(LIGHT_TRANSFER_PACKAGE_DIR ${PROJECT_SOURCE_DIR}/addon/light_transfer
      CACHE PATH "Folder the _native module is copied into")
  add_custom_command(TARGET _native POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:_native> ${LIGHT_TRANSFER_PACKAGE_DIR}/
    COMMENT "Copying _native into addon/light_transfer/")
endif()
