# `cmake --install`: the compositing library, the public headers of include/sortlast/ and the
# CMake package (find_package(sortlast CONFIG) gives sortlast::sortlast).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SORTLAST_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/sortlast)

install(TARGETS sortlast_compositing EXPORT sortlastTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  )
# render.hpp stays behind until the renderer library (sortlast::renderer, with the static render
# libraries under it) is installed and exported too.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/sortlast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp" PATTERN "render.hpp" EXCLUDE)
install(EXPORT sortlastTargets NAMESPACE sortlast:: DESTINATION ${SORTLAST_INSTALL_CMAKEDIR})

# The C++ runtime a C-only consumer of the static library must link (see sortlastConfig.cmake.in).
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND CMAKE_CXX_FLAGS MATCHES "-stdlib=libc\\+\\+")
  set(SORTLAST_CXX_RUNTIME "c++;m")
else()
  set(SORTLAST_CXX_RUNTIME "stdc++;m")
endif()
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/sortlastConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sortlastConfig.cmake
  INSTALL_DESTINATION ${SORTLAST_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sortlastConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sortlastConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/sortlastConfigVersion.cmake
  DESTINATION ${SORTLAST_INSTALL_CMAKEDIR})
