// Reading a layout's voxels: whole, by box with positioned reads, or as an inflated stream.
#include "sortlast/volume/voxel_layout.hpp"

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "sortlast/volume/file_bytes.hpp"
#include "sortlast/volume/hdf5.hpp"

namespace sortlast {

using detail::ReadOnlyFile;

void decode_layout_voxels(const VoxelLayout& layout, std::span<const std::byte> bytes, float* out) {
  decode_voxels_into(bytes, layout.type, layout.endian, out);
  scale_in_place(std::span(out, bytes.size() / voxel_bytes(layout.type)), layout.scaling);
}

void decode_layout_voxels(const VoxelLayout& layout, std::span<const std::byte> bytes, VoxelArray& out,
                          std::int64_t first) {
  decode_voxels_into(bytes, layout.type, layout.endian, layout.scaling, out, first);
}

VoxelArray layout_voxel_array(const VoxelLayout& layout, std::int64_t count) {
  return VoxelArray::zeros(layout.type, count, layout.scaling);
}

VoxelArray read_layout_box(const VoxelLayout& layout, const Dims3& lo, const Dims3& size) {
  if (layout.streamed()) throw std::logic_error("read_layout_box: " + layout.what + " is read as a stream");
  if (!layout.hdf5_dataset.empty()) return read_hdf5_box(layout, lo, size);
  for (int a = 0; a < 3; ++a)
    if (lo[a] < 0 || size[a] < 0 || lo[a] + size[a] > layout.dims[a])
      throw std::logic_error("read_layout_box: box outside the volume");
  const std::int64_t count = size[0] * size[1] * size[2];
  VoxelArray out = layout_voxel_array(layout, count);
  if (count == 0) return out;
  const std::unique_ptr<DataRangeReader> encoded = layout.encoded ? layout.encoded->open() : nullptr;
  std::optional<ReadOnlyFile> file;
  if (!encoded) file.emplace(layout.data_path, layout.what);
  const auto vb = static_cast<std::int64_t>(voxel_bytes(layout.type));
  const std::int64_t nx = layout.dims[0], ny = layout.dims[1];
  // Whole rows make each z plane of the box one contiguous run; otherwise one run per row.
  const bool whole_rows = size[0] == nx;
  const std::int64_t run_voxels = whole_rows ? nx * size[1] : size[0];
  std::vector<std::byte> run(static_cast<std::size_t>(run_voxels * vb));
  std::int64_t at = 0;
  for (std::int64_t z = lo[2]; z < lo[2] + size[2]; ++z)
    for (std::int64_t y = lo[1]; y < lo[1] + size[1]; y += whole_rows ? size[1] : 1) {
      const std::int64_t first = ((z * ny + y) * nx + lo[0]) * vb;
      if (encoded) encoded->read(first, run);
      else if (file->read_at(run, layout.data_offset + first) != static_cast<std::int64_t>(run.size()))
        throw std::runtime_error(layout.what + ": truncated: the file ended while reading voxels");
      decode_layout_voxels(layout, run, out, at);
      at += run_voxels;
    }
  return out;
}

Volume read_layout(const VoxelLayout& layout, const std::string& source) {
  Volume v;
  v.dims = layout.dims;
  v.spacing = layout.spacing;
  v.origin = layout.origin;
  v.source = source;
  if (!layout.streamed()) {
    v.voxels = read_layout_box(layout, {0, 0, 0}, layout.dims).to_floats();
  } else {
    // Inflate a few planes at a time, so that only the floats are held whole.
    InflatedVoxelStream stream(layout);
    const auto vb = static_cast<std::int64_t>(voxel_bytes(layout.type));
    const std::int64_t plane = layout.dims[0] * layout.dims[1];
    const std::int64_t planes = std::max<std::int64_t>(1, (std::int64_t{16} << 20) / (plane * vb));
    // The floats grow as data arrives: a small corrupt file claiming huge dimensions costs no
    // more memory than it really inflates to.
    std::vector<std::byte> bytes;
    for (std::int64_t z = 0; z < layout.dims[2]; z += planes) {
      const std::int64_t n = std::min(planes, layout.dims[2] - z) * plane;
      bytes.resize(static_cast<std::size_t>(n * vb));
      stream.read_exact(bytes);
      v.voxels.resize(static_cast<std::size_t>(z * plane + n));
      decode_layout_voxels(layout, bytes, v.voxels.data() + z * plane);
    }
    stream.finish();
  }
  update_value_range(v);
  return v;
}

struct InflatedVoxelStream::State {
  ReadOnlyFile file;
  std::string what;
  z_stream z{};
  bool z_open = false;
  std::vector<std::byte> input;
  std::int64_t next_in = 0, file_end = 0;  // compressed bytes not yet read: [next_in, file_end)
  std::int64_t expected = 0, delivered = 0, skip = 0;
  bool ended = false;  // the last gzip member ended with no input after it
  std::unique_ptr<DataRangeReader> encoded;  // set: the bytes come from it, not from zlib

  State(const VoxelLayout& layout, std::int64_t chunk)
      : file(layout.data_path, layout.what), what(layout.what),
        input(static_cast<std::size_t>(std::clamp<std::int64_t>(chunk, 64, INT_MAX))),
        next_in(layout.data_offset), file_end(detail::file_size_checked(layout.data_path)),
        expected(layout.data_bytes()), skip(layout.skip_inflated) {
    if (layout.encoded) {
      encoded = layout.encoded->open();
      return;
    }
    if (inflateInit2(&z, 15 + 32) != Z_OK)  // 15 + 32: accept gzip or zlib headers
      throw std::runtime_error(what + ": cannot start zlib");
    z_open = true;
  }
  ~State() {
    if (z_open) inflateEnd(&z);
  }

  bool input_left() const { return z.avail_in > 0 || next_in < file_end; }

  // Inflates up to n bytes into `out`; returns how many (fewer only at the end of the stream).
  std::int64_t pull(std::byte* out, std::int64_t n) {
    std::int64_t got = 0;
    while (got < n && !ended) {
      if (z.avail_in == 0 && next_in < file_end) {
        const std::int64_t want = std::min<std::int64_t>(static_cast<std::int64_t>(input.size()), file_end - next_in);
        const std::int64_t read = file.read_at(std::span(input.data(), static_cast<std::size_t>(want)), next_in);
        if (read <= 0) throw std::runtime_error(what + ": read failed (file shrank?)");
        next_in += read;
        z.next_in = reinterpret_cast<Bytef*>(input.data());
        z.avail_in = static_cast<uInt>(read);
      }
      z.next_out = reinterpret_cast<Bytef*>(out + got);
      z.avail_out = static_cast<uInt>(std::min<std::int64_t>(n - got, INT_MAX));
      const uInt before = z.avail_out;
      const int rc = inflate(&z, Z_NO_FLUSH);
      const std::int64_t produced = before - z.avail_out;
      got += produced;
      if (rc == Z_STREAM_END) {
        // A gzip file may hold several members; a further member continues the data.
        if (!input_left()) ended = true;
        else if (inflateReset(&z) != Z_OK) throw std::runtime_error(what + ": corrupt compressed data");
      } else if (rc == Z_BUF_ERROR || (rc == Z_OK && produced == 0 && !input_left())) {
        if (input_left()) throw std::runtime_error(what + ": corrupt compressed data");
        ended = true;  // the stream stops in the middle: truncated
      } else if (rc != Z_OK) {
        throw std::runtime_error(what + ": corrupt compressed data (zlib: " +
                                 std::string(z.msg ? z.msg : std::to_string(rc)) + ")");
      }
    }
    return got;
  }
};

InflatedVoxelStream::InflatedVoxelStream(const VoxelLayout& layout, std::int64_t chunk_bytes)
    : state_(std::make_unique<State>(layout, chunk_bytes)) {
  if (!layout.streamed()) throw std::logic_error("InflatedVoxelStream: " + layout.what + " is not a stream");
}

InflatedVoxelStream::~InflatedVoxelStream() = default;

void InflatedVoxelStream::read_exact(std::span<std::byte> out) {
  State& s = *state_;
  if (s.encoded) {
    if (s.delivered + static_cast<std::int64_t>(out.size()) > s.expected)
      throw std::logic_error("InflatedVoxelStream: read past the data of " + s.what);
    s.encoded->read(s.delivered, out);
    s.delivered += static_cast<std::int64_t>(out.size());
    return;
  }
  std::byte scratch[4096];
  while (s.skip > 0) {
    const std::int64_t n = s.pull(scratch, std::min<std::int64_t>(s.skip, sizeof scratch));
    if (n == 0) break;
    s.skip -= n;
  }
  const auto want = static_cast<std::int64_t>(out.size());
  const std::int64_t got = s.skip > 0 ? 0 : s.pull(out.data(), want);
  s.delivered += got;
  if (got < want)
    throw std::runtime_error(s.what + ": truncated compressed data: " + std::to_string(s.delivered) +
                             " bytes where " + std::to_string(s.expected) + " are needed");
}

void InflatedVoxelStream::finish() {
  if (state_->encoded) {
    state_->encoded->finish();
    return;
  }
  std::byte spare[64];
  if (state_->pull(spare, sizeof spare) > 0)
    throw std::runtime_error(state_->what + ": compressed data holds more than the " +
                             std::to_string(state_->expected) + " bytes the dimensions need");
}

std::int64_t InflatedVoxelStream::chunk_bytes() const { return static_cast<std::int64_t>(state_->input.size()); }

}  // namespace sortlast
