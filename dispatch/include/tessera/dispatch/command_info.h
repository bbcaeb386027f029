#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "tessera/dispatch_table.h"

namespace tessera {

// What the API description says about one command, by slot.
struct CommandInfo {
  enum : std::uint32_t {
    kGlx = 1u << 0,           // a GLX command (window system), not GL
    kSync = 1u << 1,          // returns a value or writes output: the caller must wait for it
    kReturns = 1u << 2,       // has a return value
    kFaker = 1u << 3,         // the faker answers or watches it (contexts, GetProcAddress)
    kWindowSystem = 1u << 4,  // Tessera's cr* commands: contexts, windows, swaps on the wire
  };
  const char* name;
  std::uint32_t opcode;  // stable wire number from dispatch/spec/opcodes.txt
  std::uint32_t flags;
  const char* ret;       // C return type
  const char* params;    // C parameter list, "GLenum mode, GLint first"
  const char* category;  // first GL/GLX version that has it, else the extension
  // The registry's alias (same behaviour) when its C signature passes the same way: a slot
  // that cannot handle this command may take the alias's (glShaderSourceARB is
  // glShaderSource). Else nullptr.
  const char* abi_alias;
};

extern const CommandInfo kCommands[kCommandCount];

// Names glvnd's libGL.so.1 exports that the registry does not describe.
extern const char* const kUnsupportedExports[];
extern const std::size_t kUnsupportedExportCount;

// Slot of a command by name, or -1.
int find_command(std::string_view name);
// Slot of a command by opcode, or -1.
int find_opcode(std::uint32_t opcode);

inline RawSlot* raw_slots(DispatchTable& t) {
  return reinterpret_cast<RawSlot*>(&t);
}
inline const RawSlot* raw_slots(const DispatchTable& t) {
  return reinterpret_cast<const RawSlot*>(&t);
}

}  // namespace tessera
