#include "sortlast/io/png.hpp"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "sortlast/io/atomic_file.hpp"

namespace sortlast {

namespace {

// Where libpng's callbacks leave their messages: the error before jumping back to png_guarded, and
// the last warning, which often says what the error means ("Invalid IHDR data" follows the reason).
struct PngErrorSink {
  char error[256] = "unknown libpng error";
  char warning[256] = "";

  std::string describe() const { return warning[0] != '\0' ? std::string(error) + ": " + warning : error; }
};

void copy_message(char (&to)[256], png_const_charp message) {
  std::strncpy(to, message != nullptr ? message : "unknown libpng error", sizeof to - 1);
  to[sizeof to - 1] = '\0';
}

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  if (auto* sink = static_cast<PngErrorSink*>(png_get_error_ptr(png))) copy_message(sink->error, message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp png, png_const_charp message) {
  if (auto* sink = static_cast<PngErrorSink*>(png_get_error_ptr(png))) copy_message(sink->warning, message);
}

// Runs `calls`, which must only call libpng and touch no object with a destructor, under a libpng
// error trap: returns false when libpng reported an error (its message is in the PngErrorSink).
// The frames a longjmp skips are libpng's and `calls`', so no C++ destructor is ever skipped.
template <class Calls>
bool png_guarded(png_structp png, Calls&& calls) noexcept {
  if (setjmp(png_jmpbuf(png))) return false;
  calls();
  return true;
}

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw std::runtime_error(path.string() + ": " + problem);
}

enum class PngDirection { read, write };

// Owns a libpng read or write struct and its info struct.
template <PngDirection D>
class PngHandle {
 public:
  explicit PngHandle(PngErrorSink& sink)
      : png_(D == PngDirection::read
                 ? png_create_read_struct(PNG_LIBPNG_VER_STRING, &sink, on_png_error, on_png_warning)
                 : png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, on_png_error, on_png_warning)) {
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
  }
  ~PngHandle() {
    if constexpr (D == PngDirection::read) png_destroy_read_struct(&png_, &info_, nullptr);
    else png_destroy_write_struct(&png_, &info_);
  }
  PngHandle(const PngHandle&) = delete;
  PngHandle& operator=(const PngHandle&) = delete;
  bool ok() const { return png_ != nullptr && info_ != nullptr; }
  png_structp png() const { return png_; }
  png_infop info() const { return info_; }

 private:
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

using PngWriter = PngHandle<PngDirection::write>;
using PngReader = PngHandle<PngDirection::read>;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// Checks write_png's arguments; throws naming `what` when they describe no PNG.
void check_png_arguments(const std::string& what, std::int64_t width, std::int64_t height, int channels,
                         const std::uint8_t* pixels) {
  if (channels < 1 || channels > 4)
    fail(what, "cannot write a PNG of " + std::to_string(channels) + " channels (expected 1 to 4)");
  constexpr std::int64_t max_side = 0x7fffffff;
  if (width < 1 || height < 1 || width > max_side || height > max_side || width > max_side / channels)
    fail(what, "cannot write a PNG of " + std::to_string(width) + "x" + std::to_string(height) +
                   " pixels (each side must be between 1 and 2^31 - 1)");
  if (pixels == nullptr) fail(what, "cannot write a PNG without pixels");
}

// Writes the PNG's header, rows and end through `png`, whose output is already set up; false
// when libpng reported an error.
bool write_png_rows(png_structp png, png_infop info, std::int64_t width, std::int64_t height, int channels,
                    const std::uint8_t* pixels) noexcept {
  static constexpr int color_types[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                        PNG_COLOR_TYPE_RGBA};
  const auto w = static_cast<png_uint_32>(width), h = static_cast<png_uint_32>(height);
  const std::size_t row_bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  const int color_type = color_types[channels - 1];
  return png_guarded(png, [&] {
    // Speed over size, since a frame of an orbit or of the viewer is waited for: zlib's fastest
    // level and one filter for every row instead of libpng's trial of all five. Of the one-filter
    // choices "up" is the cheapest and smallest on rendered frames (docs/rendering.md).
    static_assert(kPngZlibLevel >= 0 && kPngZlibLevel <= 9);
    png_set_compression_level(png, kPngZlibLevel);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
    png_set_IHDR(png, info, w, h, 8, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (png_uint_32 y = 0; y < h; ++y) png_write_row(png, pixels + y * row_bytes);
    png_write_end(png, nullptr);
  });
}

void append_png_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  bool appended = true;
  try {
    out->insert(out->end(), data, data + length);
  } catch (...) {
    appended = false;
  }
  if (!appended) png_error(png, "out of memory");
}

void flush_nothing(png_structp) {}

}  // namespace

void write_png(const std::filesystem::path& path, std::int64_t width, std::int64_t height, int channels,
               const std::uint8_t* pixels) {
  check_png_arguments(path.string(), width, height, channels, pixels);
  AtomicFile file(path);
  PngErrorSink sink;
  PngWriter writer(sink);
  if (!writer.ok()) fail(path, "cannot write PNG: libpng could not allocate its state");
  png_structp png = writer.png();
  std::FILE* out = file.handle();
  if (!png_guarded(png, [&] { png_init_io(png, out); }) ||
      !write_png_rows(png, writer.info(), width, height, channels, pixels))
    fail(path, std::string("cannot write PNG: ") + sink.describe());
  file.commit();
}

std::vector<std::uint8_t> encode_png(std::int64_t width, std::int64_t height, int channels, const std::uint8_t* pixels) {
  check_png_arguments("PNG in memory", width, height, channels, pixels);
  std::vector<std::uint8_t> bytes;
  PngErrorSink sink;
  PngWriter writer(sink);
  if (!writer.ok()) fail("PNG in memory", "cannot write PNG: libpng could not allocate its state");
  png_structp png = writer.png();
  std::vector<std::uint8_t>* out = &bytes;
  if (!png_guarded(png, [&] {
        png_set_write_fn(png, out, append_png_bytes, flush_nothing);
      }) ||
      !write_png_rows(png, writer.info(), width, height, channels, pixels))
    fail("PNG in memory", std::string("cannot write PNG: ") + sink.describe());
  return bytes;
}

PngImage read_png(const std::filesystem::path& path) {
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) {
    const int error_number = errno;
    fail(path, std::string("cannot open: ") + std::strerror(error_number));
  }
  PngErrorSink sink;
  PngReader reader(sink);
  if (!reader.ok()) fail(path, "cannot read PNG: libpng could not allocate its state");
  png_structp png = reader.png();
  png_infop info = reader.info();
  std::FILE* in = file.get();
  png_uint_32 w = 0, h = 0;
  int channels = 0;
  const bool header_read = png_guarded(png, [&] {
    png_init_io(png, in);
    png_read_info(png, info);
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    w = png_get_image_width(png, info);
    h = png_get_image_height(png, info);
    channels = png_get_channels(png, info);
  });
  if (!header_read) fail(path, std::string("cannot read PNG: ") + sink.describe());
  if (channels < 1 || channels > 4 || png_get_bit_depth(png, info) != 8)
    fail(path, "cannot read PNG: unsupported pixel layout");

  const std::size_t row_bytes = std::size_t{w} * static_cast<std::size_t>(channels);
  constexpr std::size_t max_bytes = std::size_t{1} << 32;
  if (row_bytes > max_bytes / h) fail(path, "cannot read PNG: " + std::to_string(w) + "x" + std::to_string(h) +
                                                " pixels is too large for this reader");

  PngImage image;
  image.width = w;
  image.height = h;
  image.channels = channels;
  image.pixels.resize(row_bytes * h);
  std::vector<png_bytep> rows(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = image.pixels.data() + y * row_bytes;
  png_bytepp row_pointers = rows.data();
  const bool pixels_read = png_guarded(png, [&] {
    png_read_image(png, row_pointers);
    png_read_end(png, nullptr);
  });
  if (!pixels_read) fail(path, std::string("cannot read PNG: ") + sink.describe());
  return image;
}

}  // namespace sortlast
