# `cmake --install`: the compositing library, the renderer (when built), the public headers of
# include/sortlast/ and the CMake package (find_package(sortlast CONFIG) gives sortlast::sortlast
# and, in a project that enables C++, sortlast::renderer).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SORTLAST_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/sortlast)

install(TARGETS sortlast_compositing EXPORT sortlastTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  )
install(EXPORT sortlastTargets NAMESPACE sortlast:: DESTINATION ${SORTLAST_INSTALL_CMAKEDIR})

# The renderer (sortlast::renderer: render.hpp and the sl_renderer_* functions of sortlast.h),
# when it is built: its library and the static libraries under it (which hold no public header),
# in an export set of their own that sortlastConfig.cmake loads where their dependencies are found.
if(SORTLAST_BUILD_RENDER)
  install(TARGETS sortlast_renderer sortlast_pipeline sortlast_render sortlast_partition sortlast_volume sortlast_io
    sortlast_annotate
    EXPORT sortlastRendererTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
    )
  install(EXPORT sortlastRendererTargets NAMESPACE sortlast:: DESTINATION ${SORTLAST_INSTALL_CMAKEDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/sortlast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
    FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
else()
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/sortlast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
    FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp" PATTERN "render.hpp" EXCLUDE)
endif()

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
