# Annotations drawn into a final image on rank 0: the colour legend (a scalar bar with its
# numbers), its text set in a TrueType font through FreeType (Debian: libfreetype-dev). The
# default font is DejaVu Sans (Debian: fonts-dejavu-core), found here and compiled in; the
# environment variable SORTLAST_FONT names another at run time.
find_package(Freetype REQUIRED)
find_file(SORTLAST_DEFAULT_FONT DejaVuSans.ttf
  PATHS /usr/share/fonts/truetype/dejavu /usr/share/fonts/dejavu /usr/share/fonts/TTF
  DOC "the TrueType font of the legend's text (fonts-dejavu-core's DejaVuSans.ttf)" NO_DEFAULT_PATH)
if(NOT SORTLAST_DEFAULT_FONT)
  message(FATAL_ERROR "DejaVuSans.ttf not found under /usr/share/fonts: install Debian's fonts-dejavu-core, "
                      "or set SORTLAST_DEFAULT_FONT to a TrueType font")
endif()

add_library(sortlast_annotate font.cpp legend.cpp)
set_target_properties(sortlast_annotate PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(sortlast_annotate PRIVATE SORTLAST_DEFAULT_FONT="${SORTLAST_DEFAULT_FONT}")
target_link_libraries(sortlast_annotate
  PUBLIC sortlast_image
  PRIVATE Freetype::Freetype $<BUILD_INTERFACE:sortlast_warnings>)
