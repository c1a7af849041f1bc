# The Python module sortlast._core (pybind11) over the public C++ API; python/sortlast/ is the
# package around it. Built by `pip install .` at the repository root (scikit-build-core, see
# pyproject.toml), which sets SORTLAST_BUILD_PYTHON and installs into the wheel's sortlast/.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)
pybind11_add_module(sortlast_python MODULE core.cpp)
set_target_properties(sortlast_python PROPERTIES OUTPUT_NAME _core)
target_link_libraries(sortlast_python PRIVATE sortlast::sortlast $<BUILD_INTERFACE:sortlast_warnings>)
install(TARGETS sortlast_python LIBRARY DESTINATION sortlast)

# sortlast._render (python/renderer.cpp): the renderer, when the render libraries are built
# (pip install . builds them: pyproject.toml sets SORTLAST_BUILD_RENDER).
if(SORTLAST_BUILD_RENDER)
  pybind11_add_module(sortlast_python_render MODULE renderer.cpp)
  set_target_properties(sortlast_python_render PROPERTIES OUTPUT_NAME _render)
  target_link_libraries(sortlast_python_render PRIVATE sortlast::renderer $<BUILD_INTERFACE:sortlast_warnings>)
  install(TARGETS sortlast_python_render LIBRARY DESTINATION sortlast)
endif()
