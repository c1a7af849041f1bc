// The state of an IceT context: one typed value per IceT enum below ICET_STATE_SIZE, as IceT's
// icetGet* and icetStateSet* functions see it. A value is an array of one IceT type (boolean,
// integer, float, double, pointer) or a scratch buffer (ICET_VOID), with the time stamp of its
// last change. The C functions over it are in state.cpp.
#pragma once

#include <IceT.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "icet/icet_dev.hpp"

namespace sortlast::icet {

// Bytes of one entry of an IceT type; 0 for ICET_NULL and for a type that is no state type.
std::size_t type_width(IceTEnum type);

struct StateValue {
  IceTEnum type = ICET_NULL;
  IceTSizeType count = 0;  // entries (bytes for a buffer)
  std::unique_ptr<std::byte[]> data;
  std::size_t capacity = 0;  // bytes held by data, at least count * type_width(type)
  IceTTimeStamp time = 0;
};

class State {
 public:
  // The value of `pname`, or null when pname is not below ICET_STATE_SIZE.
  StateValue* find(IceTEnum pname);
  const StateValue* find(IceTEnum pname) const;

  // Makes `pname` an array of `count` entries of `type` and returns its storage (uninitialised;
  // null when count is 0). The storage is reused when it is large enough. The time stamp advances.
  void* allocate(IceTEnum pname, IceTEnum type, IceTSizeType count);
  // Sets `pname` to `count` entries of `type` copied from `entries`.
  void set(IceTEnum pname, IceTEnum type, IceTSizeType count, const void* entries);

  // Typed helpers for the library's own code (the state must hold that type; see state.cpp).
  void set_integer(IceTEnum pname, IceTInt value) { set(pname, ICET_INT, 1, &value); }
  void set_integers(IceTEnum pname, std::span<const IceTInt> values) {
    set(pname, ICET_INT, static_cast<IceTSizeType>(values.size()), values.data());
  }
  void set_boolean(IceTEnum pname, bool value) {
    const IceTBoolean b = value ? ICET_TRUE : ICET_FALSE;
    set(pname, ICET_BOOLEAN, 1, &b);
  }
  void set_double(IceTEnum pname, IceTDouble value) { set(pname, ICET_DOUBLE, 1, &value); }
  void set_doubles(IceTEnum pname, std::span<const IceTDouble> values) {
    set(pname, ICET_DOUBLE, static_cast<IceTSizeType>(values.size()), values.data());
  }
  void set_floats(IceTEnum pname, std::span<const IceTFloat> values) {
    set(pname, ICET_FLOAT, static_cast<IceTSizeType>(values.size()), values.data());
  }
  void set_pointer(IceTEnum pname, const void* value) { set(pname, ICET_POINTER, 1, &value); }

  // The first entry of `pname` converted to an integer, double or boolean (0 when it is empty or
  // not a number); the entries of an integer array (empty when it holds another type).
  IceTInt integer(IceTEnum pname) const;
  IceTDouble real(IceTEnum pname) const;
  bool boolean(IceTEnum pname) const { return integer(pname) != 0; }
  std::span<const IceTInt> integers(IceTEnum pname) const;
  std::span<const IceTDouble> doubles(IceTEnum pname) const;
  const void* pointer(IceTEnum pname) const;

  // Copies every value of `other` (icetCopyState).
  void copy_from(const State& other);

 private:
  std::vector<StateValue> values_ = std::vector<StateValue>(ICET_STATE_SIZE);
};

// The next time stamp (process-wide, increasing).
IceTTimeStamp next_time_stamp();

}  // namespace sortlast::icet
