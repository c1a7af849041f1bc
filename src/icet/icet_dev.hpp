// The developer functions of IceT's Core library that other IceT libraries call (IceTGL: the state,
// the diagnostics and the timers), declared here because Debian's paraview-dev installs only the
// public headers. Their signatures are IceT 2.2's ABI, read off the calls IceTGL and IceTMPI make;
// docs/icet.md lists them.
#pragma once

#include <IceT.h>

#include <cstdint>

extern "C" {

typedef std::uint64_t IceTTimeStamp;

// The state of the current context: set a value (copied), ask its type, count and the time of its
// last change, or borrow a pointer to it (valid until the value next changes).
void icetStateSetDoublev(IceTEnum pname, IceTSizeType num_entries, const IceTDouble* data);
void icetStateSetFloatv(IceTEnum pname, IceTSizeType num_entries, const IceTFloat* data);
void icetStateSetIntegerv(IceTEnum pname, IceTSizeType num_entries, const IceTInt* data);
void icetStateSetBooleanv(IceTEnum pname, IceTSizeType num_entries, const IceTBoolean* data);
void icetStateSetPointerv(IceTEnum pname, IceTSizeType num_entries, const IceTVoid** data);
void icetStateSetDouble(IceTEnum pname, IceTDouble value);
void icetStateSetFloat(IceTEnum pname, IceTFloat value);
void icetStateSetInteger(IceTEnum pname, IceTInt value);
void icetStateSetBoolean(IceTEnum pname, IceTBoolean value);
void icetStateSetPointer(IceTEnum pname, const IceTVoid* value);
IceTEnum icetStateGetType(IceTEnum pname);
IceTSizeType icetStateGetNumEntries(IceTEnum pname);
IceTTimeStamp icetStateGetTime(IceTEnum pname);
IceTTimeStamp icetGetTimeStamp(void);
const IceTDouble* icetUnsafeStateGetDouble(IceTEnum pname);
const IceTFloat* icetUnsafeStateGetFloat(IceTEnum pname);
const IceTInt* icetUnsafeStateGetInteger(IceTEnum pname);
const IceTBoolean* icetUnsafeStateGetBoolean(IceTEnum pname);
const IceTVoid** icetUnsafeStateGetPointer(IceTEnum pname);
const IceTVoid* icetUnsafeStateGetBuffer(IceTEnum pname);
IceTDouble* icetStateAllocateDouble(IceTEnum pname, IceTSizeType num_entries);
IceTFloat* icetStateAllocateFloat(IceTEnum pname, IceTSizeType num_entries);
IceTInt* icetStateAllocateInteger(IceTEnum pname, IceTSizeType num_entries);
IceTBoolean* icetStateAllocateBoolean(IceTEnum pname, IceTSizeType num_entries);
IceTVoid** icetStateAllocatePointer(IceTEnum pname, IceTSizeType num_entries);
// A scratch buffer of at least num_bytes kept in the state under pname.
IceTVoid* icetGetStateBuffer(IceTEnum pname, IceTSizeType num_bytes);
void icetStateCheckMemory(void);

// Reports a diagnostic of `level` (ICET_DIAG_ERRORS, _WARNINGS or _DEBUG) with a printf format;
// an error or warning also becomes the value icetGetError returns next.
void icetRaiseDiagnostic(IceTEnum type, IceTBitField level, const char* file, int line, const char* format, ...)
    __attribute__((format(printf, 5, 6)));

// The timers behind ICET_RENDER_TIME, ICET_BUFFER_READ_TIME and the rest: each Begin/End pair adds
// its wall time to its state value.
void icetTimingRenderBegin(void);
void icetTimingRenderEnd(void);
void icetTimingBufferReadBegin(void);
void icetTimingBufferReadEnd(void);
void icetTimingBufferWriteBegin(void);
void icetTimingBufferWriteEnd(void);
void icetTimingCompressBegin(void);
void icetTimingCompressEnd(void);
void icetTimingInterlaceBegin(void);
void icetTimingInterlaceEnd(void);
void icetTimingBlendBegin(void);
void icetTimingBlendEnd(void);
void icetTimingCollectBegin(void);
void icetTimingCollectEnd(void);
void icetTimingDrawFrameBegin(void);
void icetTimingDrawFrameEnd(void);

}  // extern "C"
