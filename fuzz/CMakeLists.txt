# libFuzzer targets (SORTLAST_FUZZ=ON, clang only): the wire decoders, the .npy reader, and the
# NRRD, NIfTI, .vti and MetaImage volume readers, each built with -fsanitize=fuzzer,address,undefined. The library
# code they exercise is compiled again here with the same instrumentation, so coverage guides the
# fuzzer into it; the project's own libraries stay as they are. scripts/fuzz builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SORTLAST_FUZZ=ON needs clang for libFuzzer (e.g. -DCMAKE_CXX_COMPILER=clang++-14); "
                      "this build uses ${CMAKE_CXX_COMPILER_ID}")
endif()

# The copied libraries link what their originals link; imported targets found in other folders
# (io/ links Threads for its frame writer) must be found here too.
find_package(Threads REQUIRED)

set(SORTLAST_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)

# An instrumented copy of library `lib`: the same sources, include folders, definitions and
# libraries, compiled with coverage (fuzzer-no-link) and the sanitizers.
function(sortlast_fuzz_copy lib)
  get_target_property(sources ${lib} SOURCES)
  get_target_property(dir ${lib} SOURCE_DIR)
  set(absolute)
  foreach(s IN LISTS sources)
    cmake_path(ABSOLUTE_PATH s BASE_DIRECTORY ${dir} OUTPUT_VARIABLE a)
    list(APPEND absolute ${a})
  endforeach()
  add_library(${lib}_fuzz STATIC ${absolute})
  target_include_directories(${lib}_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/src)
  get_target_property(libs ${lib} LINK_LIBRARIES)
  if(libs)
    target_link_libraries(${lib}_fuzz PUBLIC ${libs})
  endif()
  if(DEFINED SORTLAST_SOURCE_DATA_DIR)
    target_compile_definitions(${lib}_fuzz PRIVATE SORTLAST_SOURCE_DATA_DIR="${SORTLAST_SOURCE_DATA_DIR}")
  endif()
  target_compile_options(${lib}_fuzz PRIVATE -fsanitize=fuzzer-no-link ${SORTLAST_FUZZ_FLAGS})
endfunction()

sortlast_fuzz_copy(sortlast_io)
sortlast_fuzz_copy(sortlast_volume)

# fuzz_<name> from fuzz_<name>.cpp, linked with the given libraries.
function(sortlast_add_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${SORTLAST_FUZZ_FLAGS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${SORTLAST_FUZZ_FLAGS})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} sortlast_warnings)
endfunction()

sortlast_add_fuzzer(wire sortlast_composite)
sortlast_add_fuzzer(npy sortlast_io_fuzz)
sortlast_add_fuzzer(nrrd sortlast_volume_fuzz)
sortlast_add_fuzzer(nifti sortlast_volume_fuzz)
sortlast_add_fuzzer(vti sortlast_volume_fuzz)
sortlast_add_fuzzer(metaimage sortlast_volume_fuzz)

# The seed corpus generator: an ordinary program (the encoders need no instrumentation).
add_executable(sortlast_fuzz_seeds make_seeds.cpp)
target_include_directories(sortlast_fuzz_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/render)
target_link_libraries(sortlast_fuzz_seeds PRIVATE sortlast_composite sortlast_io ZLIB::ZLIB PkgConfig::LZ4 sortlast_warnings)

add_custom_target(fuzz DEPENDS fuzz_wire fuzz_npy fuzz_nrrd fuzz_nifti fuzz_vti fuzz_metaimage sortlast_fuzz_seeds)
