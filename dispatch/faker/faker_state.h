#pragma once

// The faker's state as its generated entry points see it.
//
// GL calls go through tls_current, the calling thread's current table: the head of the SPU
// chain once the thread has made a context current through the faker, and a refusing table
// before that (a GL call with no context of ours is an error, never silently forwarded).
// GLX calls go to the head of the chain directly; while an SPU is inside a call into the real
// libGL (in_real_call), GLX entry points re-entered from that library go straight to the real
// functions, so the faker never intercepts its own calls.

#include <cstddef>
#include <string>

#include "tessera/dispatch_table.h"

namespace tessera::faker {

// Initial-exec TLS: one load from the thread pointer, no __tls_get_addr on the hot path.
extern constinit thread_local const DispatchTable* tls_current
    __attribute__((tls_model("initial-exec")));
extern constinit thread_local int tls_real_depth __attribute__((tls_model("initial-exec")));

inline bool in_real_call() {
  return tls_real_depth > 0;
}

// The head of the process's SPU chain, loaded on first use (CR_SPU_CHAIN, CR_SPU_OPTIONS).
// A chain that cannot be loaded ends the program with a message saying why.
const DispatchTable& chain_head();

// The real GLX function of a slot, for calls re-entered from inside the real libGL.
void* real_proc(std::size_t slot);
template <std::size_t I, class S>
typename S::Real real_glx() {
  return reinterpret_cast<typename S::Real>(real_proc(I));
}

void on_context_created(GLXContext ctx, const char* how);
void on_context_destroyed(GLXContext ctx);
// False (and a message) for a context the faker did not make.
bool may_make_current(GLXContext ctx, const char* how);
void on_make_current(Bool ok, GLXContext ctx);

__GLXextFuncPtr glXGetProcAddress(const GLubyte* name);
__GLXextFuncPtr glXGetProcAddressARB(const GLubyte* name);

void* unsupported_export(const char* name);

// An error message said once per key for the process (a refused command, an EGL platform).
void log_once(const std::string& key, const std::string& message);

// Our exported functions by slot, and those of glvnd's names the registry lacks (in the order
// of kUnsupportedExports).
extern const RawFn kEntryPoints[kCommandCount];
extern const RawFn kUnsupportedEntryPoints[];

}  // namespace tessera::faker
