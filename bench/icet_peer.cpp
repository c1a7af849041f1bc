// icet_peer: composites the same subimages as `sortlast composite` with IceT 2.2 and reports the
// same statistics, so that the two can be set side by side (bench/paper_sweep.py).
//
//   mpirun -n P icet_peer --strategy bswap|radixkr|radixk [--repeat R] [--no-interlace]
//                         --out final.npy [--stats stats.json] IMG_0.npy ... IMG_{P-1}.npy
//
// Rank i reads IMG_i, an (H, W, 4) float32 (or float64) array of premultiplied RGBA over a blank
// (all zero) background; the images are listed front to back, so IceT's composite order is the
// identity. IceT is set up for exactly that: one tile of W x H shown on rank 0, colour format
// ICET_IMAGE_COLOR_RGBA_FLOAT with no depth, ICET_COMPOSITE_MODE_BLEND (IceT's blend is the
// premultiplied "over", front + (1 - front.alpha) * back, as ours), ICET_ORDERED_COMPOSITE with
// icetCompositeOrder(0, 1, ..., P-1), ICET_STRATEGY_SEQUENTIAL (with a single tile it hands all
// processes to the single-image strategy, then collects the pieces on the display rank) and the
// single-image strategy asked for. icetCompositeImage gets the pixels as they are (no valid-pixel
// viewport, no projection, so IceT finds the blank pixels itself while compressing) and a black,
// fully transparent background, so no background correction happens. IceT treats a pixel as
// blank when its alpha is zero; ours is blank when every channel is zero. For premultiplied
// pixels the two agree; the sweep checks the images against each other.
//
// Times come from IceT's own timers, read on every rank after each frame:
//   t_comp   = ICET_COMPRESS_TIME + ICET_BLEND_TIME + ICET_INTERLACE_TIME: IceT's run-length
//              compression and decompression (ours: t_encode), blending (ours: t_composite) and
//              the interlacing of images that IceT does to balance load (ours: part of encoding).
//   t_comm   = ICET_COMPOSITE_TIME - t_comp - ICET_COLLECT_TIME: what is left of IceT's compositing
//              time: sending, receiving and waiting, plus IceT's small bookkeeping.
//   t_gather = ICET_COLLECT_TIME: gathering the final pieces on rank 0 (ours: t_gather).
//   t_frame  = the wall time of icetCompositeImage from the barrier before it, the largest over
//              ranks (ours: t_frame, the whole call until rank 0 holds the final image).
//   ICET_COMPOSITE_TIME is IceT's ICET_TOTAL_DRAW_TIME less ICET_RENDER_TIME and
//   ICET_BUFFER_READ_TIME (both close to zero for a pre-rendered image); all of them are also
//   written per rank under "icet_timers".
// As in sortlast's statistics, the top-level t_comp, t_comm and t_total are the largest over ranks
// (t_total of t_comp + t_comm), and the medians of those over the R runs.
//
// Bytes: IceT counts only bytes sent (ICET_BYTES_SENT, collection included), never bytes received,
// so the peer hands IceT a communicator that forwards every call to IceT's own MPI communicator and
// notes, for every message sent, its destination and size (counted as IceT counts them: elements
// times element size). Rank 0 turns those notes into bytes received per rank, so m_max is the
// paper's Mmax over the compositing messages (collection excluded, as in ours), and bytes_sent is
// all ranks' compositing bytes. The notes are split into stages (a rank's sends after it has
// completed a receive or wait start a new stage), which gives the per-stage message sizes the
// network model needs. ICET_BYTES_SENT is written too, and "counts_agree" says whether the notes
// add up to it on every rank.
#include <IceT.h>
#include <IceTMPI.h>
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <span>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sortlast/io/atomic_file.hpp"
#include "sortlast/io/npy.hpp"
#include "sortlast/io/stats_json.hpp"

namespace {

// ---------------------------------------------------------------------------------------------
// What IceT sent: one record per message, kept by the counting communicator below.

enum class Traffic : std::int64_t { compose = 0, collect = 1, other = 2 };

struct SendRecord {
  std::int64_t stage = 0;
  std::int64_t dest = 0;  // world rank
  std::int64_t bytes = 0;
  Traffic kind = Traffic::compose;
};

// The messages this rank sent during one frame, and the stage bookkeeping: a send that follows a
// completed receive or wait opens a new stage.
struct TrafficLog {
  std::vector<SendRecord> sends;
  std::int64_t stage = 0;
  bool sent_any = false;
  bool completed_since_send = false;

  void reset() { *this = TrafficLog(); }
  void compose_send(int dest, std::int64_t bytes) {
    if (sent_any && completed_since_send) ++stage;
    sent_any = true;
    completed_since_send = false;
    sends.push_back({stage, dest, bytes, Traffic::compose});
  }
  void other_send(int dest, std::int64_t bytes, Traffic kind) { sends.push_back({stage, dest, bytes, kind}); }
  void completed() { completed_since_send = true; }
};

std::int64_t type_width(IceTEnum type) {
  switch (type) {
    case ICET_BOOLEAN:
    case ICET_BYTE: return 1;
    case ICET_SHORT: return 2;
    case ICET_INT:
    case ICET_FLOAT: return 4;
    case ICET_DOUBLE: return 8;
    default: return 0;
  }
}

// ---------------------------------------------------------------------------------------------
// The counting communicator: an IceTCommunicator whose every function forwards to `inner` (IceT's
// MPI communicator) after noting the message in `log`. `world` maps this communicator's ranks to
// ranks of MPI_COMM_WORLD, so that Subset communicators report world destinations.

struct Counting {
  IceTCommunicator inner = nullptr;
  std::vector<int> world;
  TrafficLog* log = nullptr;
};

Counting& state(IceTCommunicator self) { return *static_cast<Counting*>(self->data); }
IceTCommunicator inner(IceTCommunicator self) { return state(self).inner; }
int world_rank(IceTCommunicator self, int rank) { return state(self).world.at(static_cast<std::size_t>(rank)); }

IceTCommunicator make_counting(IceTCommunicator inner_comm, std::vector<int> world, TrafficLog* log);

IceTCommunicator c_duplicate(IceTCommunicator self) {
  IceTCommunicator dup = inner(self)->Duplicate(inner(self));
  return dup == ICET_COMM_NULL ? ICET_COMM_NULL : make_counting(dup, state(self).world, state(self).log);
}
void c_destroy(IceTCommunicator self) {
  IceTCommunicator in = inner(self);
  in->Destroy(in);
  delete static_cast<Counting*>(self->data);
  delete self;
}
IceTCommunicator c_subset(IceTCommunicator self, int count, const IceTInt32* ranks) {
  IceTCommunicator sub = inner(self)->Subset(inner(self), count, ranks);
  if (sub == ICET_COMM_NULL) return ICET_COMM_NULL;
  std::vector<int> world;
  for (int i = 0; i < count; ++i) world.push_back(world_rank(self, ranks[i]));
  return make_counting(sub, std::move(world), state(self).log);
}
void c_barrier(IceTCommunicator self) { inner(self)->Barrier(inner(self)); }
void c_send(IceTCommunicator self, const void* buf, int count, IceTEnum type, int dest, int tag) {
  state(self).log->compose_send(world_rank(self, dest), count * type_width(type));
  inner(self)->Send(inner(self), buf, count, type, dest, tag);
}
void c_recv(IceTCommunicator self, void* buf, int count, IceTEnum type, int src, int tag) {
  inner(self)->Recv(inner(self), buf, count, type, src, tag);
  state(self).log->completed();
}
void c_sendrecv(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum sendtype, int dest, int sendtag,
                void* recvbuf, int recvcount, IceTEnum recvtype, int src, int recvtag) {
  state(self).log->compose_send(world_rank(self, dest), sendcount * type_width(sendtype));
  inner(self)->Sendrecv(inner(self), sendbuf, sendcount, sendtype, dest, sendtag, recvbuf, recvcount, recvtype, src,
                        recvtag);
  state(self).log->completed();
}
// Notes that a collective sends `count` elements of `type` from this rank to the root (root >= 0)
// or to every other rank (root < 0).
void note_collective(IceTCommunicator self, int count, IceTEnum type, int root, Traffic kind) {
  IceTCommunicator in = inner(self);
  const int me = in->Comm_rank(in), n = in->Comm_size(in);
  for (int r = 0; r < n; ++r)
    if (r != me && (root < 0 || r == root)) state(self).log->other_send(world_rank(self, r), count * type_width(type), kind);
}
void c_gather(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf, int root) {
  note_collective(self, sendcount, type, root, Traffic::collect);
  inner(self)->Gather(inner(self), sendbuf, sendcount, type, recvbuf, root);
}
void c_gatherv(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf,
               const int* recvcounts, const int* recvoffsets, int root) {
  note_collective(self, sendcount, type, root, Traffic::collect);
  inner(self)->Gatherv(inner(self), sendbuf, sendcount, type, recvbuf, recvcounts, recvoffsets, root);
}
void c_allgather(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf) {
  note_collective(self, sendcount, type, -1, Traffic::other);
  inner(self)->Allgather(inner(self), sendbuf, sendcount, type, recvbuf);
}
void c_alltoall(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf) {
  note_collective(self, sendcount, type, -1, Traffic::other);
  inner(self)->Alltoall(inner(self), sendbuf, sendcount, type, recvbuf);
}
IceTCommRequest c_isend(IceTCommunicator self, const void* buf, int count, IceTEnum type, int dest, int tag) {
  state(self).log->compose_send(world_rank(self, dest), count * type_width(type));
  return inner(self)->Isend(inner(self), buf, count, type, dest, tag);
}
IceTCommRequest c_irecv(IceTCommunicator self, void* buf, int count, IceTEnum type, int src, int tag) {
  return inner(self)->Irecv(inner(self), buf, count, type, src, tag);
}
void c_wait(IceTCommunicator self, IceTCommRequest* request) {
  inner(self)->Wait(inner(self), request);
  state(self).log->completed();
}
int c_waitany(IceTCommunicator self, int count, IceTCommRequest* requests) {
  const int which = inner(self)->Waitany(inner(self), count, requests);
  state(self).log->completed();
  return which;
}
int c_size(IceTCommunicator self) { return inner(self)->Comm_size(inner(self)); }
int c_rank(IceTCommunicator self) { return inner(self)->Comm_rank(inner(self)); }

IceTCommunicator make_counting(IceTCommunicator inner_comm, std::vector<int> world, TrafficLog* log) {
  auto* comm = new IceTCommunicatorStruct{};
  comm->Duplicate = c_duplicate;
  comm->Destroy = c_destroy;
  comm->Subset = c_subset;
  comm->Barrier = c_barrier;
  comm->Send = c_send;
  comm->Recv = c_recv;
  comm->Sendrecv = c_sendrecv;
  comm->Gather = c_gather;
  comm->Gatherv = c_gatherv;
  comm->Allgather = c_allgather;
  comm->Alltoall = c_alltoall;
  comm->Isend = c_isend;
  comm->Irecv = c_irecv;
  comm->Wait = c_wait;
  comm->Waitany = c_waitany;
  comm->Comm_size = c_size;
  comm->Comm_rank = c_rank;
  comm->data = new Counting{inner_comm, std::move(world), log};
  return comm;
}

// ---------------------------------------------------------------------------------------------
// One frame's measurements on one rank, sent to rank 0 as doubles.

struct RankFrame {
  double compress = 0, blend = 0, interlace = 0, collect = 0, composite = 0, total_draw = 0, render = 0,
         buffer_read = 0, icet_bytes_sent = 0;
  double wall = 0;  // seconds in icetCompositeImage on this rank, from the barrier before it
  double t_comp() const { return compress + blend + interlace; }
  double t_comm() const { return composite - t_comp() - collect; }
};
constexpr int kFrameDoubles = 10;

RankFrame read_icet_timers() {
  RankFrame f;
  icetGetDoublev(ICET_COMPRESS_TIME, &f.compress);
  icetGetDoublev(ICET_BLEND_TIME, &f.blend);
  icetGetDoublev(ICET_INTERLACE_TIME, &f.interlace);
  icetGetDoublev(ICET_COLLECT_TIME, &f.collect);
  icetGetDoublev(ICET_COMPOSITE_TIME, &f.composite);
  icetGetDoublev(ICET_TOTAL_DRAW_TIME, &f.total_draw);
  icetGetDoublev(ICET_RENDER_TIME, &f.render);
  icetGetDoublev(ICET_BUFFER_READ_TIME, &f.buffer_read);
  IceTInt sent = 0;
  icetGetIntegerv(ICET_BYTES_SENT, &sent);
  f.icet_bytes_sent = sent;
  return f;
}

// Everything rank 0 knows about one frame after gathering from all ranks.
struct Frame {
  std::vector<RankFrame> ranks;
  std::vector<std::vector<SendRecord>> sends;  // per sending rank
};

Frame gather_frame(const RankFrame& mine, const TrafficLog& log, int rank, int size) {
  Frame frame;
  double mine_flat[kFrameDoubles] = {mine.compress, mine.blend,  mine.interlace,   mine.collect,        mine.composite,
                                     mine.total_draw, mine.render, mine.buffer_read, mine.icet_bytes_sent, mine.wall};
  std::vector<double> all(rank == 0 ? static_cast<std::size_t>(size) * kFrameDoubles : 0);
  MPI_Gather(mine_flat, kFrameDoubles, MPI_DOUBLE, all.data(), kFrameDoubles, MPI_DOUBLE, 0, MPI_COMM_WORLD);

  std::vector<std::int64_t> flat;
  for (const SendRecord& s : log.sends)
    flat.insert(flat.end(), {s.stage, s.dest, s.bytes, static_cast<std::int64_t>(s.kind)});
  int count = static_cast<int>(flat.size());
  std::vector<int> counts(rank == 0 ? static_cast<std::size_t>(size) : 0), offsets(counts.size());
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<std::int64_t> all_sends;
  if (rank == 0) {
    int total = 0;
    for (int r = 0; r < size; ++r) offsets[static_cast<std::size_t>(r)] = std::exchange(total, total + counts[static_cast<std::size_t>(r)]);
    all_sends.resize(static_cast<std::size_t>(total));
  }
  MPI_Gatherv(flat.data(), count, MPI_INT64_T, all_sends.data(), counts.data(), offsets.data(), MPI_INT64_T, 0,
              MPI_COMM_WORLD);
  if (rank != 0) return frame;

  for (int r = 0; r < size; ++r) {
    const double* d = &all[static_cast<std::size_t>(r) * kFrameDoubles];
    frame.ranks.push_back({d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9]});
    std::vector<SendRecord> mine_sends;
    const std::size_t begin = static_cast<std::size_t>(offsets[static_cast<std::size_t>(r)]);
    for (std::size_t i = begin; i < begin + static_cast<std::size_t>(counts[static_cast<std::size_t>(r)]); i += 4)
      mine_sends.push_back({all_sends[i], all_sends[i + 1], all_sends[i + 2], static_cast<Traffic>(all_sends[i + 3])});
    frame.sends.push_back(std::move(mine_sends));
  }
  return frame;
}

struct StageTraffic {
  std::int64_t bytes_sent = 0, bytes_received = 0, messages_sent = 0, messages_received = 0;
};

// Per rank, per stage: compositing bytes and messages sent and received (a message counts as
// received in the sender's stage).
std::vector<std::vector<StageTraffic>> stage_traffic(const Frame& frame) {
  const std::size_t n = frame.ranks.size();
  std::int64_t stages = 0;
  for (const auto& list : frame.sends)
    for (const SendRecord& s : list)
      if (s.kind == Traffic::compose) stages = std::max(stages, s.stage + 1);
  std::vector<std::vector<StageTraffic>> out(n, std::vector<StageTraffic>(static_cast<std::size_t>(stages)));
  for (std::size_t r = 0; r < n; ++r)
    for (const SendRecord& s : frame.sends[r]) {
      if (s.kind != Traffic::compose) continue;
      StageTraffic& mine = out[r][static_cast<std::size_t>(s.stage)];
      mine.bytes_sent += s.bytes;
      mine.messages_sent += 1;
      StageTraffic& theirs = out.at(static_cast<std::size_t>(s.dest))[static_cast<std::size_t>(s.stage)];
      theirs.bytes_received += s.bytes;
      theirs.messages_received += 1;
    }
  return out;
}

struct FrameSummary {
  double t_comp = 0, t_comm = 0, t_total = 0, t_gather = 0;
  double t_frame = 0;  // the largest over ranks of the wall time of icetCompositeImage (collection on)
  std::int64_t m_max = 0, bytes_sent = 0;
};

FrameSummary summarize_frame(const Frame& frame) {
  FrameSummary s;
  for (const RankFrame& r : frame.ranks) {
    s.t_comp = std::max(s.t_comp, r.t_comp());
    s.t_comm = std::max(s.t_comm, r.t_comm());
    s.t_total = std::max(s.t_total, r.t_comp() + r.t_comm());
    s.t_gather = std::max(s.t_gather, r.collect);
    s.t_frame = std::max(s.t_frame, r.wall);
  }
  for (const auto& stages : stage_traffic(frame)) {
    std::int64_t received = 0;
    for (const StageTraffic& t : stages) {
      received += t.bytes_received;
      s.bytes_sent += t.bytes_sent;
    }
    s.m_max = std::max(s.m_max, received);
  }
  return s;
}

// One rank's entry of the statistics: its bytes by stage (as IceT's messages show them), its
// times and IceT's own timers. `counts_agree` turns false when IceT's byte counter and the
// messages disagree.
nlohmann::json rank_json(const Frame& frame, const std::vector<StageTraffic>& traffic, std::size_t r,
                         bool& counts_agree) {
  const RankFrame& f = frame.ranks[r];
  nlohmann::json stages = nlohmann::json::array();
  std::int64_t sent = 0, received = 0;
  for (const StageTraffic& t : traffic) {
    stages.push_back({{"bytes_sent", t.bytes_sent},
                      {"bytes_received", t.bytes_received},
                      {"messages_sent", t.messages_sent},
                      {"messages_received", t.messages_received}});
    sent += t.bytes_sent;
    received += t.bytes_received;
  }
  std::int64_t noted = 0, collect = 0;
  for (const SendRecord& s : frame.sends[r]) {
    noted += s.bytes;
    if (s.kind == Traffic::collect) collect += s.bytes;
  }
  counts_agree = counts_agree && static_cast<double>(noted) == f.icet_bytes_sent;
  return {{"rank", r},
          {"bytes_sent", sent},
          {"bytes_received", received},
          {"bytes_sent_collect", collect},
          {"t_comp", f.t_comp()},
          {"t_comm", f.t_comm()},
          {"t_gather", f.collect},
          {"t_frame", f.wall},
          {"icet_timers",
           {{"ICET_COMPRESS_TIME", f.compress},
            {"ICET_BLEND_TIME", f.blend},
            {"ICET_INTERLACE_TIME", f.interlace},
            {"ICET_COLLECT_TIME", f.collect},
            {"ICET_COMPOSITE_TIME", f.composite},
            {"ICET_TOTAL_DRAW_TIME", f.total_draw},
            {"ICET_RENDER_TIME", f.render},
            {"ICET_BUFFER_READ_TIME", f.buffer_read},
            {"ICET_BYTES_SENT", static_cast<std::int64_t>(f.icet_bytes_sent)}}},
          {"stages", stages}};
}

nlohmann::json frame_json(const Frame& frame, const std::vector<FrameSummary>& runs, const std::string& method,
                          std::int64_t width, std::int64_t height, const std::string& strategy_name, bool interlace) {
  const auto median_of = [&](double FrameSummary::*field) {
    std::vector<double> v;
    for (const FrameSummary& s : runs) v.push_back(s.*field);
    return sortlast::median(v);
  };
  const auto traffic = stage_traffic(frame);
  nlohmann::json per_rank = nlohmann::json::array();
  bool counts_agree = true;
  double icet_bytes_all = 0;
  for (std::size_t r = 0; r < frame.ranks.size(); ++r) {
    per_rank.push_back(rank_json(frame, traffic[r], r, counts_agree));
    icet_bytes_all += frame.ranks[r].icet_bytes_sent;
  }
  nlohmann::json list = nlohmann::json::array();
  for (const FrameSummary& s : runs)
    list.push_back({{"t_comp", s.t_comp}, {"t_comm", s.t_comm}, {"t_total", s.t_total}, {"t_gather", s.t_gather},
                    {"t_frame", s.t_frame}, {"m_max", s.m_max}});
  return {{"method", method},
          {"ranks", frame.ranks.size()},
          {"width", width},
          {"height", height},
          {"format", "rgba32"},
          {"pixel_bytes", 16},
          {"t_comp", median_of(&FrameSummary::t_comp)},
          {"t_comm", median_of(&FrameSummary::t_comm)},
          {"t_total", median_of(&FrameSummary::t_total)},
          {"t_gather", median_of(&FrameSummary::t_gather)},
          {"t_frame", median_of(&FrameSummary::t_frame)},
          {"m_max", runs.back().m_max},
          {"bytes_sent", runs.back().bytes_sent},
          {"repeat", runs.size()},
          {"runs", list},
          {"icet",
           {{"version", ICET_VERSION},
            {"strategy", "ICET_STRATEGY_SEQUENTIAL"},
            {"single_image_strategy", strategy_name},
            {"interlace_images", interlace},
            {"bytes_sent_all", static_cast<std::int64_t>(icet_bytes_all)},
            {"counts_agree", counts_agree},
            {"notes",
             "per_rank[].stages hold only what IceT's messages show (bytes and messages); IceT has no per-stage "
             "timers. bytes_sent and m_max count compositing messages; bytes_sent_collect and "
             "ICET_BYTES_SENT include the collection on rank 0."}}},
          {"per_rank", per_rank}};
}

// ---------------------------------------------------------------------------------------------

struct Args {
  std::string strategy = "bswap";
  std::string out, stats;
  std::vector<std::string> images;
  int repeat = 1;
  bool no_interlace = false;
};

IceTEnum strategy_enum(const std::string& name) {
  if (name == "bswap") return ICET_SINGLE_IMAGE_STRATEGY_BSWAP;
  if (name == "radixkr") return ICET_SINGLE_IMAGE_STRATEGY_RADIXKR;
  if (name == "radixk") return ICET_SINGLE_IMAGE_STRATEGY_RADIXK;
  if (name == "tree") return ICET_SINGLE_IMAGE_STRATEGY_TREE;
  throw std::invalid_argument("--strategy " + name + ": expected bswap, radixkr, radixk or tree");
}

// True on every rank when any rank passes a non-empty error; that rank prints it.
bool any_failed(const std::string& error, int rank) {
  int mine = error.empty() ? 0 : 1, any = 0;
  if (mine) std::fprintf(stderr, "icet_peer (rank %d): %s\n", rank, error.c_str());
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return any != 0;
}

std::string icet_error_name(IceTEnum e) {
  switch (e) {
    case ICET_NO_ERROR: return "";
    case ICET_SANITY_CHECK_FAIL: return "ICET_SANITY_CHECK_FAIL";
    case ICET_INVALID_ENUM: return "ICET_INVALID_ENUM";
    case ICET_BAD_CAST: return "ICET_BAD_CAST";
    case ICET_OUT_OF_MEMORY: return "ICET_OUT_OF_MEMORY";
    case ICET_INVALID_OPERATION: return "ICET_INVALID_OPERATION";
    case ICET_INVALID_VALUE: return "ICET_INVALID_VALUE";
    default: return "IceT error " + std::to_string(e);
  }
}

// Reads this rank's subimage as float RGBA; returns its height and width.
std::vector<float> read_subimage(const std::string& path, std::int64_t& height, std::int64_t& width) {
  const sortlast::NpyArray a = sortlast::read_npy(path);
  if (a.shape.size() != 3 || a.shape[2] != 4)
    throw std::runtime_error(path + ": shape " + sortlast::npy_shape_string(a.shape) + ", expected (H, W, 4) RGBA");
  if (a.type == sortlast::NpyType::uint8) throw std::runtime_error(path + ": uint8, expected float32 or float64");
  height = a.shape[0];
  width = a.shape[1];
  const std::size_t n = static_cast<std::size_t>(height * width * 4);
  std::vector<float> pixels(n);
  if (a.type == sortlast::NpyType::float32) {
    std::memcpy(pixels.data(), a.data.data(), n * sizeof(float));
  } else {
    std::vector<double> wide(n);
    std::memcpy(wide.data(), a.data.data(), n * sizeof(double));
    std::transform(wide.begin(), wide.end(), pixels.begin(), [](double v) { return static_cast<float>(v); });
  }
  return pixels;
}

// This rank's subimage and its size, after the arguments and every rank's image size are
// agreed; false on every rank (each failing rank having said why) when any of it fails.
bool read_input(const Args& args, int rank, int size, std::vector<float>& pixels, std::int64_t& height,
                std::int64_t& width) {
  std::string error;
  try {
    (void)strategy_enum(args.strategy);
    if (static_cast<int>(args.images.size()) != size)
      throw std::invalid_argument("got " + std::to_string(args.images.size()) + " images for " + std::to_string(size) +
                                  " ranks: pass exactly one image per rank, front to back");
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (any_failed(rank == 0 ? error : std::string(), rank) || !error.empty()) return false;
  try {
    pixels = read_subimage(args.images[static_cast<std::size_t>(rank)], height, width);
    if (width > 65535 || height > 65535) throw std::runtime_error("image larger than IceT's 32-bit pixel counts allow");
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (any_failed(error, rank)) return false;
  std::int64_t mine[2] = {height, width}, first[2] = {height, width};
  MPI_Bcast(first, 2, MPI_INT64_T, 0, MPI_COMM_WORLD);
  if (mine[0] != first[0] || mine[1] != first[1])
    error = args.images[static_cast<std::size_t>(rank)] + " is " + std::to_string(height) + "x" +
            std::to_string(width) + " but " + args.images[0] + " is " + std::to_string(first[0]) + "x" +
            std::to_string(first[1]);
  return !any_failed(error, rank);
}

// The IceT state of every frame, in the current context: one width x height tile, float RGBA
// blended in rank order, the sequential strategy with `args.strategy` for the single image, the
// image collected on rank 0. Returns IceT's error name ("" when none).
std::string set_up_icet(const Args& args, int size, std::int64_t width, std::int64_t height) {
  icetDiagnostics(ICET_DIAG_ERRORS | ICET_DIAG_ALL_NODES);
  icetResetTiles();
  icetAddTile(0, 0, static_cast<IceTSizeType>(width), static_cast<IceTSizeType>(height), 0);
  icetPhysicalRenderSize(static_cast<IceTInt>(width), static_cast<IceTInt>(height));
  icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_FLOAT);
  icetSetDepthFormat(ICET_IMAGE_DEPTH_NONE);
  icetCompositeMode(ICET_COMPOSITE_MODE_BLEND);
  icetEnable(ICET_ORDERED_COMPOSITE);
  std::vector<IceTInt> order(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) order[static_cast<std::size_t>(r)] = r;
  icetCompositeOrder(order.data());
  icetStrategy(ICET_STRATEGY_SEQUENTIAL);
  icetSingleImageStrategy(strategy_enum(args.strategy));
  icetDisable(ICET_CORRECT_COLORED_BACKGROUND);
  icetEnable(ICET_COLLECT_IMAGES);
  if (args.no_interlace) icetDisable(ICET_INTERLACE_IMAGES);
  else icetEnable(ICET_INTERLACE_IMAGES);
  return icet_error_name(icetGetError());
}

// Rank 0's files: the composited image as .npy and the statistics. Throws naming the problem.
void write_outputs(const Args& args, const std::vector<float>& result, std::int64_t width, std::int64_t height,
                   const Frame& last, const std::vector<FrameSummary>& runs, const std::string& strategy_name) {
  sortlast::NpyArray out;
  out.type = sortlast::NpyType::float32;
  out.shape = {height, width, 4};
  out.data.resize(result.size() * sizeof(float));
  std::memcpy(out.data.data(), result.data(), out.data.size());
  sortlast::write_npy(args.out, out);
  if (args.stats.empty()) return;
  const auto json = frame_json(last, runs, "icet-" + args.strategy, width, height, strategy_name, !args.no_interlace);
  const std::string text = json.dump(2) + "\n";
  sortlast::write_file_atomically(args.stats, std::as_bytes(std::span(text)));
}

int run(const Args& args, int rank, int size) {
  std::int64_t height = 0, width = 0;
  std::vector<float> pixels;
  if (!read_input(args, rank, size, pixels, height, width)) return 1;

  TrafficLog log;
  IceTCommunicator mpi_comm = icetCreateMPICommunicator(MPI_COMM_WORLD);
  std::vector<int> world(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) world[static_cast<std::size_t>(r)] = r;
  IceTCommunicator counting = make_counting(mpi_comm, world, &log);
  IceTContext context = icetCreateContext(counting);
  std::string error = set_up_icet(args, size, width, height);
  if (any_failed(error.empty() ? error : "setting up IceT: " + error, rank)) return 1;
  const std::string strategy_name = icetGetSingleImageStrategyName();

  const IceTFloat background[4] = {0, 0, 0, 0};
  std::vector<FrameSummary> runs;
  Frame last;
  std::vector<float> result;
  for (int i = 0; i < args.repeat; ++i) {
    MPI_Barrier(MPI_COMM_WORLD);
    log.reset();
    const double start = MPI_Wtime();
    IceTImage image = icetCompositeImage(pixels.data(), nullptr, nullptr, nullptr, nullptr, background);
    const double wall = MPI_Wtime() - start;
    error = icet_error_name(icetGetError());
    if (any_failed(error.empty() ? error : "icetCompositeImage: " + error, rank)) return 1;
    RankFrame timers = read_icet_timers();
    timers.wall = wall;
    if (rank == 0 && i + 1 == args.repeat) {
      if (icetImageGetWidth(image) != width || icetImageGetHeight(image) != height) {
        error = "IceT returned a " + std::to_string(icetImageGetWidth(image)) + "x" +
                std::to_string(icetImageGetHeight(image)) + " image";
      } else {
        result.resize(static_cast<std::size_t>(width * height * 4));
        icetImageCopyColorf(image, result.data(), ICET_IMAGE_COLOR_RGBA_FLOAT);
      }
    }
    Frame frame = gather_frame(timers, log, rank, size);
    if (rank == 0) {
      runs.push_back(summarize_frame(frame));
      last = std::move(frame);
    }
  }
  icetDestroyContext(context);
  // The context destroyed its own duplicate of the communicator; this one is ours.
  counting->Destroy(counting);

  if (rank == 0 && error.empty()) {
    try {
      write_outputs(args, result, width, height, last, runs, strategy_name);
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  return any_failed(rank == 0 ? error : std::string(), rank) ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);

  Args args;
  CLI::App app{"icet_peer: composite one subimage per rank (.npy, front to back) with IceT's ordered blending"};
  app.add_option("--strategy", args.strategy, "IceT single-image strategy: bswap, radixkr, radixk, tree")
      ->capture_default_str();
  app.add_option("--repeat", args.repeat, "composite the same subimages this many times; times are medians")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_flag("--no-interlace", args.no_interlace, "disable ICET_INTERLACE_IMAGES (on by default, as in IceT)");
  app.add_option("--out", args.out, "final image as .npy (H, W, 4) float32")->required();
  app.add_option("--stats", args.stats, "write statistics as JSON (the keys of sortlast's statistics)");
  app.add_option("images", args.images, "one (H, W, 4) .npy per rank, front to back")->required();
  int code = 0;
  try {
    app.parse(argc, argv);
    code = run(args, rank, size);
  } catch (const CLI::ParseError& e) {
    code = rank == 0 ? app.exit(e) : e.get_exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "icet_peer (rank %d): %s\n", rank, e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return code;
}
