sortlast_add_unit_test(io_test
  atomic_file_test.cpp
  frame_paths_test.cpp
  frame_writer_test.cpp
  npy_test.cpp
  image_io_test.cpp
  depth_io_test.cpp
  png_test.cpp
)
target_link_libraries(io_test PRIVATE sortlast_io ZLIB::ZLIB)  # ZLIB: png_test inflates the IDAT
