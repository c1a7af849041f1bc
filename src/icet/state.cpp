// The state machine: IceT's icetGet*, icetEnable and icetDisable for clients, and the icetState*
// developer functions the IceT GL layer calls. Values convert on the way out as in IceT (any
// number to any number type; pointers only to pointers), and every enum is checked against
// ICET_STATE_SIZE before it is used as an index.
#include <algorithm>
#include <atomic>
#include <cstring>

#include "icet/context.hpp"

namespace sortlast::icet {

std::size_t type_width(IceTEnum type) {
  switch (type) {
    case ICET_BOOLEAN: return sizeof(IceTBoolean);
    case ICET_BYTE: return sizeof(IceTByte);
    case ICET_SHORT: return sizeof(IceTShort);
    case ICET_INT: return sizeof(IceTInt);
    case ICET_FLOAT: return sizeof(IceTFloat);
    case ICET_DOUBLE: return sizeof(IceTDouble);
    case ICET_POINTER: return sizeof(IceTVoid*);
    case ICET_VOID: return 1;
    default: return 0;
  }
}

IceTTimeStamp next_time_stamp() {
  static std::atomic<IceTTimeStamp> stamp{0};
  return ++stamp;
}

StateValue* State::find(IceTEnum pname) { return pname < ICET_STATE_SIZE ? &values_[pname] : nullptr; }
const StateValue* State::find(IceTEnum pname) const { return pname < ICET_STATE_SIZE ? &values_[pname] : nullptr; }

void* State::allocate(IceTEnum pname, IceTEnum type, IceTSizeType count) {
  StateValue* v = find(pname);
  if (v == nullptr) return nullptr;
  count = std::max<IceTSizeType>(count, 0);
  const std::size_t bytes = static_cast<std::size_t>(count) * type_width(type);
  if (bytes > v->capacity) {
    v->data = std::make_unique<std::byte[]>(bytes);
    v->capacity = bytes;
  }
  v->type = type;
  v->count = count;
  v->time = next_time_stamp();
  return count > 0 ? v->data.get() : nullptr;
}

void State::set(IceTEnum pname, IceTEnum type, IceTSizeType count, const void* entries) {
  StateValue* v = find(pname);
  if (v == nullptr) return;
  count = entries == nullptr ? 0 : std::max<IceTSizeType>(count, 0);
  const std::size_t bytes = static_cast<std::size_t>(count) * type_width(type);
  // `entries` may lie in this value's own storage (a value set from itself): copied before the
  // old storage goes.
  if (bytes > v->capacity) {
    auto fresh = std::make_unique<std::byte[]>(bytes);
    std::memcpy(fresh.get(), entries, bytes);
    v->data = std::move(fresh);
    v->capacity = bytes;
  } else if (bytes > 0) {
    std::memmove(v->data.get(), entries, bytes);
  }
  v->type = type;
  v->count = count;
  v->time = next_time_stamp();
}

namespace {

// Entry i of `v` as T, for any number type (0 for other types).
template <class T>
T entry_as(const StateValue& v, IceTSizeType i) {
  const std::byte* p = v.data.get();
  switch (v.type) {
    case ICET_BOOLEAN: return static_cast<T>(reinterpret_cast<const IceTBoolean*>(p)[i]);
    case ICET_BYTE: return static_cast<T>(reinterpret_cast<const IceTByte*>(p)[i]);
    case ICET_SHORT: return static_cast<T>(reinterpret_cast<const IceTShort*>(p)[i]);
    case ICET_INT: return static_cast<T>(reinterpret_cast<const IceTInt*>(p)[i]);
    case ICET_FLOAT: return static_cast<T>(reinterpret_cast<const IceTFloat*>(p)[i]);
    case ICET_DOUBLE: return static_cast<T>(reinterpret_cast<const IceTDouble*>(p)[i]);
    default: return T{};
  }
}

bool is_number(IceTEnum type) {
  return type == ICET_BOOLEAN || type == ICET_BYTE || type == ICET_SHORT || type == ICET_INT || type == ICET_FLOAT ||
         type == ICET_DOUBLE;
}

}  // namespace

IceTInt State::integer(IceTEnum pname) const {
  const StateValue* v = find(pname);
  return v && v->count > 0 && is_number(v->type) ? entry_as<IceTInt>(*v, 0) : 0;
}

IceTDouble State::real(IceTEnum pname) const {
  const StateValue* v = find(pname);
  return v && v->count > 0 && is_number(v->type) ? entry_as<IceTDouble>(*v, 0) : 0.0;
}

std::span<const IceTInt> State::integers(IceTEnum pname) const {
  const StateValue* v = find(pname);
  if (v == nullptr || v->type != ICET_INT || v->count == 0) return {};
  return {reinterpret_cast<const IceTInt*>(v->data.get()), static_cast<std::size_t>(v->count)};
}

std::span<const IceTDouble> State::doubles(IceTEnum pname) const {
  const StateValue* v = find(pname);
  if (v == nullptr || v->type != ICET_DOUBLE || v->count == 0) return {};
  return {reinterpret_cast<const IceTDouble*>(v->data.get()), static_cast<std::size_t>(v->count)};
}

const void* State::pointer(IceTEnum pname) const {
  const StateValue* v = find(pname);
  if (v == nullptr || v->type != ICET_POINTER || v->count == 0) return nullptr;
  const void* p = nullptr;
  std::memcpy(&p, v->data.get(), sizeof p);
  return p;
}

void State::copy_from(const State& other) {
  if (this == &other) return;
  for (IceTEnum p = 0; p < ICET_STATE_SIZE; ++p) {
    const StateValue& from = other.values_[p];
    set(p, from.type, from.count, from.data.get());
  }
}

namespace {

// The value of `pname` in the current state for `function`, or null after raising the error
// IceT raises for an enum that names no value.
const StateValue* readable(IceTEnum pname, const char* function) {
  State* s = current_state(function);
  if (s == nullptr) return nullptr;
  const StateValue* v = s->find(pname);
  if (v == nullptr || v->type == ICET_NULL) {
    error(ICET_INVALID_ENUM, function, "no such parameter, " + hex(pname));
    return nullptr;
  }
  return v;
}

template <class T>
void get_numbers(IceTEnum pname, T* params, const char* function) {
  const StateValue* v = readable(pname, function);
  if (v == nullptr || params == nullptr) return;
  if (!is_number(v->type)) {
    error(ICET_BAD_CAST, function, "could not cast value for " + hex(pname));
    return;
  }
  for (IceTSizeType i = 0; i < v->count; ++i) params[i] = entry_as<T>(*v, i);
}

// Settable: the state to set `pname` in, or null after an error (no context, enum too large).
State* settable(IceTEnum pname, const char* function) {
  State* s = current_state(function);
  if (s != nullptr && s->find(pname) == nullptr) {
    error(ICET_INVALID_ENUM, function, "no such parameter, " + hex(pname));
    return nullptr;
  }
  return s;
}

template <class T>
void set_array(IceTEnum pname, IceTEnum type, IceTSizeType count, const T* data, const char* function) {
  if (State* s = settable(pname, function)) {
    if (count < 0) {
      error(ICET_INVALID_VALUE, function, "negative number of entries");
      return;
    }
    s->set(pname, type, data == nullptr ? 0 : count, data);
  }
}

template <class T>
T* allocate_array(IceTEnum pname, IceTEnum type, IceTSizeType count, const char* function) {
  State* s = settable(pname, function);
  return s ? static_cast<T*>(s->allocate(pname, type, count)) : nullptr;
}

// What an unsafe get returns when the value is not of the type asked for: IceT returns null, which
// a caller would dereference, so this raises the same error and hands out zeros instead.
const void* zeros() {
  alignas(16) static const std::byte none[256] = {};
  return none;
}

const void* unsafe_get(IceTEnum pname, IceTEnum type, const char* function) {
  State* s = current_state(function);
  if (s == nullptr) return zeros();
  const StateValue* v = s->find(pname);
  if (v == nullptr || v->type != type) {
    error(ICET_SANITY_CHECK_FAIL, function,
          "mismatched types in unsafe state get of " + hex(pname) + " (" + hex(v ? v->type : ICET_NULL) + " != " +
              hex(type) + ")");
    return zeros();
  }
  return v->count > 0 ? v->data.get() : zeros();
}

void set_enabled(IceTEnum pname, bool on, const char* function) {
  if (pname < ICET_STATE_ENABLE_START || pname >= ICET_STATE_ENABLE_END) {
    error(ICET_INVALID_VALUE, function, "bad value " + hex(pname));
    return;
  }
  if (State* s = current_state(function)) s->set_boolean(pname, on);
}

}  // namespace
}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

void icetGetDoublev(IceTEnum pname, IceTDouble* params) { get_numbers(pname, params, "icetGetDoublev"); }
void icetGetFloatv(IceTEnum pname, IceTFloat* params) { get_numbers(pname, params, "icetGetFloatv"); }
void icetGetIntegerv(IceTEnum pname, IceTInt* params) { get_numbers(pname, params, "icetGetIntegerv"); }
void icetGetBooleanv(IceTEnum pname, IceTBoolean* params) { get_numbers(pname, params, "icetGetBooleanv"); }

void icetGetEnumv(IceTEnum pname, IceTEnum* params) {
  const StateValue* v = readable(pname, "icetGetEnumv");
  if (v == nullptr || params == nullptr) return;
  if (v->type == ICET_FLOAT || v->type == ICET_DOUBLE) {
    error(ICET_BAD_CAST, "icetGetEnumv", "floating-point values cannot be enumerations");
    return;
  }
  get_numbers(pname, params, "icetGetEnumv");
}

void icetGetBitFieldv(IceTEnum pname, IceTBitField* params) {
  const StateValue* v = readable(pname, "icetGetBitFieldv");
  if (v == nullptr || params == nullptr) return;
  if (v->type == ICET_FLOAT || v->type == ICET_DOUBLE) {
    error(ICET_BAD_CAST, "icetGetBitFieldv", "floating-point values cannot be bit fields");
    return;
  }
  get_numbers(pname, params, "icetGetBitFieldv");
}

void icetGetPointerv(IceTEnum pname, IceTVoid** params) {
  const StateValue* v = readable(pname, "icetGetPointerv");
  if (v == nullptr || params == nullptr) return;
  if (v->type != ICET_POINTER) {
    error(ICET_BAD_CAST, "icetGetPointerv", "could not cast value for " + hex(pname) + " to a pointer");
    return;
  }
  std::memcpy(params, v->data.get(), static_cast<std::size_t>(v->count) * sizeof(IceTVoid*));
}

void icetEnable(IceTEnum pname) { set_enabled(pname, true, "icetEnable"); }
void icetDisable(IceTEnum pname) { set_enabled(pname, false, "icetDisable"); }

IceTBoolean icetIsEnabled(IceTEnum pname) {
  if (pname < ICET_STATE_ENABLE_START || pname >= ICET_STATE_ENABLE_END) {
    error(ICET_INVALID_VALUE, "icetIsEnabled", "bad value " + hex(pname));
    return ICET_FALSE;
  }
  const StateValue* v = readable(pname, "icetIsEnabled");
  if (v == nullptr) return ICET_FALSE;
  IceTBoolean on = ICET_FALSE;
  get_numbers(pname, &on, "icetIsEnabled");
  return on ? ICET_TRUE : ICET_FALSE;
}

void icetStateSetDoublev(IceTEnum pname, IceTSizeType n, const IceTDouble* data) {
  set_array(pname, ICET_DOUBLE, n, data, "icetStateSetDoublev");
}
void icetStateSetFloatv(IceTEnum pname, IceTSizeType n, const IceTFloat* data) {
  set_array(pname, ICET_FLOAT, n, data, "icetStateSetFloatv");
}
void icetStateSetIntegerv(IceTEnum pname, IceTSizeType n, const IceTInt* data) {
  set_array(pname, ICET_INT, n, data, "icetStateSetIntegerv");
}
void icetStateSetBooleanv(IceTEnum pname, IceTSizeType n, const IceTBoolean* data) {
  set_array(pname, ICET_BOOLEAN, n, data, "icetStateSetBooleanv");
}
void icetStateSetPointerv(IceTEnum pname, IceTSizeType n, const IceTVoid** data) {
  set_array(pname, ICET_POINTER, n, data, "icetStateSetPointerv");
}
void icetStateSetDouble(IceTEnum pname, IceTDouble value) { icetStateSetDoublev(pname, 1, &value); }
void icetStateSetFloat(IceTEnum pname, IceTFloat value) { icetStateSetFloatv(pname, 1, &value); }
void icetStateSetInteger(IceTEnum pname, IceTInt value) { icetStateSetIntegerv(pname, 1, &value); }
void icetStateSetBoolean(IceTEnum pname, IceTBoolean value) { icetStateSetBooleanv(pname, 1, &value); }
void icetStateSetPointer(IceTEnum pname, const IceTVoid* value) { icetStateSetPointerv(pname, 1, &value); }

IceTEnum icetStateGetType(IceTEnum pname) {
  State* s = current_state("icetStateGetType");
  const StateValue* v = s ? s->find(pname) : nullptr;
  return v ? v->type : ICET_NULL;
}

IceTSizeType icetStateGetNumEntries(IceTEnum pname) {
  State* s = current_state("icetStateGetNumEntries");
  const StateValue* v = s ? s->find(pname) : nullptr;
  return v ? v->count : 0;
}

IceTTimeStamp icetStateGetTime(IceTEnum pname) {
  State* s = current_state("icetStateGetTime");
  const StateValue* v = s ? s->find(pname) : nullptr;
  return v ? v->time : 0;
}

IceTTimeStamp icetGetTimeStamp(void) { return next_time_stamp(); }

const IceTDouble* icetUnsafeStateGetDouble(IceTEnum pname) {
  return static_cast<const IceTDouble*>(unsafe_get(pname, ICET_DOUBLE, "icetUnsafeStateGetDouble"));
}
const IceTFloat* icetUnsafeStateGetFloat(IceTEnum pname) {
  return static_cast<const IceTFloat*>(unsafe_get(pname, ICET_FLOAT, "icetUnsafeStateGetFloat"));
}
const IceTInt* icetUnsafeStateGetInteger(IceTEnum pname) {
  return static_cast<const IceTInt*>(unsafe_get(pname, ICET_INT, "icetUnsafeStateGetInteger"));
}
const IceTBoolean* icetUnsafeStateGetBoolean(IceTEnum pname) {
  return static_cast<const IceTBoolean*>(unsafe_get(pname, ICET_BOOLEAN, "icetUnsafeStateGetBoolean"));
}
const IceTVoid** icetUnsafeStateGetPointer(IceTEnum pname) {
  return static_cast<const IceTVoid**>(const_cast<void*>(unsafe_get(pname, ICET_POINTER, "icetUnsafeStateGetPointer")));
}
const IceTVoid* icetUnsafeStateGetBuffer(IceTEnum pname) {
  return unsafe_get(pname, ICET_VOID, "icetUnsafeStateGetBuffer");
}

IceTDouble* icetStateAllocateDouble(IceTEnum pname, IceTSizeType n) {
  return allocate_array<IceTDouble>(pname, ICET_DOUBLE, n, "icetStateAllocateDouble");
}
IceTFloat* icetStateAllocateFloat(IceTEnum pname, IceTSizeType n) {
  return allocate_array<IceTFloat>(pname, ICET_FLOAT, n, "icetStateAllocateFloat");
}
IceTInt* icetStateAllocateInteger(IceTEnum pname, IceTSizeType n) {
  return allocate_array<IceTInt>(pname, ICET_INT, n, "icetStateAllocateInteger");
}
IceTBoolean* icetStateAllocateBoolean(IceTEnum pname, IceTSizeType n) {
  return allocate_array<IceTBoolean>(pname, ICET_BOOLEAN, n, "icetStateAllocateBoolean");
}
IceTVoid** icetStateAllocatePointer(IceTEnum pname, IceTSizeType n) {
  return allocate_array<IceTVoid*>(pname, ICET_POINTER, n, "icetStateAllocatePointer");
}

IceTVoid* icetGetStateBuffer(IceTEnum pname, IceTSizeType num_bytes) {
  State* s = settable(pname, "icetGetStateBuffer");
  if (s == nullptr) return nullptr;
  const StateValue* v = s->find(pname);
  if (v->type != ICET_VOID && v->type != ICET_NULL)
    warning(ICET_SANITY_CHECK_FAIL, "icetGetStateBuffer", "a state value of another type is reused as a buffer");
  return s->allocate(pname, ICET_VOID, num_bytes);
}

// IceT checks guard bytes around its state buffers here; this state keeps none.
void icetStateCheckMemory(void) {}

}  // extern "C"
