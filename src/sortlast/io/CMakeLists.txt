# Files in and out: .npy arrays, PNG pictures, statistics as JSON, and the atomic writes they all
# go through.
find_package(Threads REQUIRED)  # FrameWriter's thread
add_library(sortlast_io
  atomic_file.cpp
  frame_paths.cpp
  frame_writer.cpp
  movie.cpp
  npy.cpp
  image_io.cpp
  png.cpp
  stats_json.cpp
  resident_memory.cpp
)
target_link_libraries(sortlast_io
  PUBLIC sortlast_image sortlast_composite nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PNG::PNG ZLIB::ZLIB $<BUILD_INTERFACE:sortlast_warnings>)
