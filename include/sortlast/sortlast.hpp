// sortlast's public C++ API: sort-last image compositing on the caller's MPI communicator.
//
// Every rank of a communicator holds a full-size image of premultiplied pixels (colour channels
// already multiplied by the opacity, opacity last), rendered from its share of the data. A
// Compositor composites them with "over" in visibility order into one image on a chosen root
// rank, or leaves each rank its own piece of the result. It is made once (collectively) and used
// for every frame. Errors are sortlast::api::Error exceptions whose message names the problem.
//
// This header and sortlast.h (the C API) are all a caller may rely on; nothing under them is
// installed. MPI must be initialised before a Compositor is made and finalised after it is gone.
#pragma once

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace sortlast::api {

// The pixel formats, named as on the command line. Channels are interleaved per pixel. The
// library's one list of formats (src/sortlast/image/pixel_format_table.hpp) is checked against
// this enum when the library is built.
enum class PixelFormat {
  rgba32,  // red, green, blue, opacity as float
  ga64,    // grey, opacity as double
  ga32,    // grey, opacity as float
  rgba8,   // red, green, blue, opacity as uint8_t (0..255)
  rgbaz32, // red, green, blue, opacity, depth as float: composited by depth (the nearest
           // non-blank fragment wins, ties to the earlier rank of the order; no order needed).
           // Blank: opacity 0 or depth +inf; blank result pixels read (0, 0, 0, 0, +inf).
};

// The number of channels and the bytes of one pixel of `format`.
int channels(PixelFormat format);
std::size_t pixel_bytes(PixelFormat format);
// "rgba32", "ga64", "ga32", "rgba8", "rgbaz32", and back; parse throws Error on any other name.
std::string_view format_name(PixelFormat format);
PixelFormat parse_pixel_format(std::string_view name);
// Every pixel format, in enumerator order, and the NumPy name of a format's channel type
// ("float32", "float64" or "uint8"), for bindings that derive their tables from these.
std::span<const PixelFormat> pixel_formats();
std::string_view channel_type(PixelFormat format);

// What every failure of this API throws: a one-line message naming the input at fault.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The pixels a rank holds after compositing: those of the rectangle [x0, x1) x [y0, y1) whose
// row-major index y * width + x (whose row y, when `rows`) is congruent to `phase` modulo
// `stride` (stride 1 for every method but the interleaved ones: bsi-* over pixels, bslc and
// bsir-* over rows).
struct Region {
  std::int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::int64_t phase = 0, stride = 1;
  bool rows = false;
};

// Where a frame's result goes: the whole image to rank `root` of the communicator, or, with
// keep_distributed, each rank keeps its own piece (no gather; `root` is then ignored).
struct Target {
  int root = 0;
  bool keep_distributed = false;
};

// How a compositor composites.
struct Options {
  // A method name of `sortlast composite --method`: bs, bsbr, bslc, bsbrc, radixk, direct,
  // <bs|bsi|bsir|radixk|direct>-<full|br|rle|brc|auto>, or serial (the gather-everything reference).
  std::string method = "radixk-auto";
  // Empty: none (the result stays transparent where nothing was drawn). Otherwise one
  // premultiplied value per channel (0..1, also for rgba8), composited behind the result.
  std::vector<double> background = {};
  // How the binary-swap schedules (bs*, bsi-*) run on a process count that is not a power of
  // two: "telescope" (the rest composites apart, then joins) or "fold" (the rest first hands its
  // images to neighbours). Other schedules take either and ignore it.
  std::string remainder = "telescope";
  // radixk-*: the k of each round, whose product must be the number of ranks (4, 2 for 8 ranks);
  // empty: factors of at most 8. Refused with any other schedule.
  std::vector<int> radix = {};
  // How pixels travel between ranks: "native" (as they are), "half" (16-bit floats per channel)
  // or "rgba8" (8 bits per channel). Compositing stays in the pixel format; only what is sent is
  // rounded. rgbaz32 takes native only; rgba8 pixels take native or rgba8.
  std::string wire = "native";
  // How "over" rounds 8-bit (rgba8) pixels: "nearest" (each product of a channel and a
  // transmittance to the nearest value) or "down" (to the value below, as compositors that
  // truncate do, so that their 8-bit images can be matched). Other formats take "nearest" only.
  std::string rounding = "nearest";
  // radixk-* and direct-*: which part of a round each rank keeps: "fixed", "content" (the part its
  // pixels cover most, from the ranks' shared bounding rectangles) or "auto" (content unless the
  // encoding is full). Other schedules take auto or fixed.
  std::string parts = "auto";
  // The operator is not an option: "over" for the colour formats, depth for rgbaz32.
};

// The compositing options' vocabulary, one row per field of Options: the command's flags, the C
// setters (sl_options_set), Python's keyword arguments and the viewer's settings are read from
// these rows (and the Renderer's settings add theirs, see render.hpp's settings_table).
enum class SettingType { word, integer, number, flag, integers, numbers };
struct SettingInfo {
  std::string_view name;   // the field, the C name, the Python keyword, the viewer's field; the
                           // command's flag is --name with '-' for '_'
  SettingType type;
  std::string_view help;   // one line, as the command's --help shows it
  bool compositing;        // a field of Options (else of RenderSettings only)
  bool per_frame;          // may change between frames (else only when a Renderer is made)
};
std::span<const SettingInfo> options_table();
// The words a word option takes (empty for any other), for menus and checks.
std::vector<std::string> option_choices(std::string_view name);
// The value of option `name` in `o` as text: words as they are, numbers in the shortest form that
// reads back equal, flags as true or false, lists comma-separated ("" for none).
std::string option_text(const Options& o, std::string_view name);
// Sets option `name` of `o` from `text` (the form option_text writes; flags also take 1, 0, yes,
// no, on and off), after checking the value alone (its type, range or word). Throws Error naming
// the option as `spelled` (default: its name), as in "--wire must be native, half or rgba8".
void set_option(Options& o, std::string_view name, std::string_view text, std::string_view spelled = {});

// The result of one frame: views into the compositor's own buffer (on a single rank without a
// background, into the caller's pixels themselves), valid until the compositor's next call.
struct Frame {
  // width x height pixels of the compositor's format, of which those of `region` are the result:
  // the whole image on the root, this rank's piece when kept distributed, and empty (region
  // empty) on a rank that gets nothing.
  std::span<const std::byte> pixels;
  Region region;
  std::int64_t width = 0, height = 0;

  // `pixels` as channel values of type T, which must be the format's channel type: float for
  // rgba32 and ga32, double for ga64, std::uint8_t for rgba8.
  template <class T>
  std::span<const T> pixels_as() const {
    return {reinterpret_cast<const T*>(pixels.data()), pixels.size() / sizeof(T)};
  }
};

// What the last frame measured. The totals are the largest over ranks (times, m_max) and the sum
// (bytes_sent), known on the frame's root (Target::root, also when kept distributed) and zero
// elsewhere; the rank_ fields are this rank's own.
struct Stats {
  double t_comp = 0;    // seconds of encoding and compositing, largest over ranks
  double t_comm = 0;    // seconds inside communication, largest over ranks
  double t_total = 0;   // largest over ranks of their sum
  double t_gather = 0;  // seconds to gather the image on the root, largest over ranks
  double t_frame = 0;   // the call's wall time from a common start, largest over ranks
  std::int64_t m_max = 0;       // the most bytes any rank received (the paper's Mmax)
  std::int64_t bytes_sent = 0;  // by all ranks in all stages
  int stages = 0;               // compositing stages this rank ran
  std::int64_t rank_bytes_sent = 0, rank_bytes_received = 0;
  double rank_t_comp = 0, rank_t_comm = 0;
  // This rank's own split of rank_t_comp into finding rectangles and encoding (rank_t_encode) and
  // decoding and compositing (rank_t_composite); its time gathering the image (rank_t_gather)
  // and from the call's common start until its part was done (rank_t_frame).
  double rank_t_encode = 0, rank_t_composite = 0, rank_t_gather = 0, rank_t_frame = 0;
};

// A compositor for width x height images of one pixel format on a communicator: collective over
// `comm` (every rank makes it with the same arguments). It duplicates `comm`, so its messages
// never meet the caller's, and it owns every buffer a frame needs.
//
// Every collective call starts with one small reduction in which the ranks check that they agree
// on what must match (size, format, method and options; root, order) and that each rank's own
// input is usable. If not, every rank throws the same Error, naming the ranks and the field at
// fault, before any pixel is sent: nothing hangs, and the compositor stays usable.
class Compositor {
 public:
  // Throws Error (on every rank) for ranks that disagree on the arguments, a method, remainder,
  // radix or wire format that is unknown or that the process count, format or image does not
  // allow, an image whose bytes overflow 64 bits or exceed this machine's memory (checked before
  // allocating), a negative size or a background of the wrong length.
  Compositor(MPI_Comm comm, std::int64_t width, std::int64_t height, PixelFormat format = PixelFormat::rgba32,
             Options options = {});
  // Takes a rank's part in making a compositor that it cannot make (its arguments are unusable,
  // for `reason`): the other ranks' constructors and this call throw the same Error. Collective.
  [[noreturn]] static void refuse_creation(MPI_Comm comm, std::string_view reason);
  ~Compositor();
  Compositor(Compositor&&) noexcept;
  Compositor& operator=(Compositor&&) noexcept;

  // Composites one frame, collectively. `pixels` points at width x height premultiplied pixels of
  // the compositor's format, row-major, which are only read. `order` lists the ranks front to
  // back (order[0] nearest the viewer); empty means rank order. Throws Error (on every rank) for
  // null pixels, an order that is not a permutation of the ranks, a root that is not a rank, or
  // ranks that pass different roots, orders or targets.
  Frame composite(const void* pixels, std::span<const int> order = {}, Target target = {});
  // The same, with the pixels as channel values (width x height x channels of them, checked),
  // whose type must be the format's: float (rgba32, ga32), double (ga64), std::uint8_t (rgba8).
  Frame composite(std::span<const float> pixels, std::span<const int> order = {}, Target target = {});
  Frame composite(std::span<const double> pixels, std::span<const int> order = {}, Target target = {});
  Frame composite(std::span<const std::uint8_t> pixels, std::span<const int> order = {}, Target target = {});
  // Takes this rank's part in a frame whose input it cannot give (for `reason`, such as a render
  // that failed): the other ranks' composite() and this call throw the same Error. Collective.
  [[noreturn]] void refuse(std::string_view reason);

  const Stats& stats() const;  // of the last frame
  int rank() const;            // this rank in the communicator
  int size() const;            // the communicator's number of ranks
  std::int64_t width() const;
  std::int64_t height() const;
  PixelFormat format() const;
  std::string method() const;  // the method's canonical name

  class Impl;

 private:
  Frame composite_checked(const void* pixels, std::span<const int> order, Target target, std::string_view problem);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sortlast::api
