# The legend (src/sortlast/annotate/): its bar's colours, its text, its numbers, the font lookup;
# and one legend on a rendered 384 x 384 frame, written to legend_frame.png here to look at.
sortlast_add_unit_test(annotate_test legend_test.cpp)
target_link_libraries(annotate_test PRIVATE sortlast_annotate sortlast_render sortlast_io)
target_compile_definitions(annotate_test PRIVATE SORTLAST_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
