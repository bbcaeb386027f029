#pragma once

// Opening the stream to one server: the address, the transport, and for a real server the
// handshake (secret, compression, the server's strings and limits).

#include <memory>
#include <string>

#include "tessera/net/connection.h"
#include "tessera/net/handshake.h"

namespace tessera::pack {

struct ServerStream {
  std::unique_ptr<net::Connection> conn;
  bool has_server = false;  // false for a recording (file:) or null:, which never answer
  net::ServerInfo info;
};

// glGetString's answer from the server's handshake (vendor, renderer, version, extensions,
// shading language version), or nullptr for another name. `core`: for a core-profile
// context, which has no GL_EXTENSIONS string (glGetStringi only); `es`: for an OpenGL ES
// context.
const std::string* server_string(const net::ServerInfo& info, unsigned int name, bool core = false,
                                 bool es = false);

// Whether the server makes a context of GL major.minor (`core`: a core profile), as its
// handshake's version strings say: none above the highest it has (GLX_ARB_create_context:
// glXCreateContextAttribsARB then fails, and programs such as glxinfo try a lower one).
// A version string that does not parse allows any.
bool server_makes(const net::ServerInfo& info, int major, int minor, bool core);
// The same for an OpenGL ES context (GLX_EXT_create_context_es2_profile): ES 2.0, 3.0, 3.1
// or 3.2, not above the server's ES version; none from a server that makes no ES contexts.
bool server_makes_es(const net::ServerInfo& info, int major, int minor);

// `compress`: auto (only off this machine), on, off. `encrypt`: the encrypted channel, auto
// (only off this machine, and only with a secret), on (needs a secret), off; a recording or
// null: is never encrypted. On failure returns false and says why, naming the address.
bool open_server_stream(const std::string& where, const std::string& secret_file,
                        const std::string& compress, const std::string& encrypt,
                        const std::string& client_name, ServerStream* out, std::string* error);

}  // namespace tessera::pack

namespace tessera::pack {

// Receives until the REPLY to request `id` arrives; `reply` then holds it and `payload` its
// results (after the id). Errors the server reports are logged and skipped; replies to
// other ids are skipped, quietly when `expected(id)` says they were given up on (pipelined
// swaps), else with a warning. False when the connection fails (`error` says how).
bool wait_for_reply(net::Connection& conn, std::uint64_t id, net::Message* reply,
                    std::span<const std::byte>* payload, std::string* error,
                    bool (*expected)(void* ctx, std::uint64_t got) = nullptr, void* ctx = nullptr);

}  // namespace tessera::pack
