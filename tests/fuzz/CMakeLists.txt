# libFuzzer harnesses (LIGHT_TRANSFER_FUZZ=ON, clang; README.md, "Tests and benchmarks"): one
# executable per target, linked with the same core library (and static OpenVDB) as the module.
function(light_transfer_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE light_transfer_core)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE ${ARGN})
endfunction()

foreach(format obj off ply stl)
  light_transfer_fuzzer(fuzz_read_${format} fuzz_mesh_file.cpp
                        LIGHT_TRANSFER_FUZZ_EXTENSION=".${format}")
endforeach()
light_transfer_fuzzer(fuzz_intake fuzz_intake.cpp)
light_transfer_fuzzer(fuzz_segmentation fuzz_segmentation.cpp)
light_transfer_fuzzer(fuzz_voxelize fuzz_voxelize.cpp)
light_transfer_fuzzer(fuzz_transfer fuzz_transfer.cpp)
add_custom_target(fuzzers DEPENDS fuzz_read_obj fuzz_read_off fuzz_read_ply fuzz_read_stl fuzz_intake
                                  fuzz_segmentation fuzz_voxelize fuzz_transfer)
