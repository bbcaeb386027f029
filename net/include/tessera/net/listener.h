#pragma once

#include <chrono>
#include <memory>
#include <optional>

#include "tessera/net/address.h"
#include "tessera/net/connection.h"
#include "tessera/net/status.h"

namespace tessera::net {

struct ListenOptions {
  int backlog = 64;
  // Given to every accepted Connection.
  ConnectionOptions connection;
};

// A listening tcp or unix socket. accept() is for one thread at a time; stop() may come
// from any thread and wakes it.
class Listener {
 public:
  virtual ~Listener() = default;

  // The next peer. kTimeout when `timeout` passed first; kClosed once stop() was called
  // (also for an accept() that was waiting). kError for a failure that may be passing
  // (out of descriptors, say): the caller logs it and decides whether to go on.
  virtual Result<std::unique_ptr<Connection>> accept(
      std::optional<std::chrono::milliseconds> timeout = std::nullopt) = 0;
  // Stops accepting, for good. Idempotent.
  virtual void stop() = 0;
  // Where it listens; for tcp port 0 the port the system chose.
  virtual const Address& address() const = 0;
  // Only this machine can connect: a unix socket, or tcp bound to a loopback address
  // (127.0.0.0/8, ::1), as the system resolved the host. tcp://0.0.0.0 or a host's own
  // name is reachable from other machines.
  virtual bool loopback_only() const = 0;
};

// tcp://HOST:PORT binds HOST (tcp://:PORT means 127.0.0.1: serving other machines is asked
// for with tcp://0.0.0.0:PORT). unix:// removes a stale socket file left by a server that
// is gone, refuses a path where a server still answers or that is no socket, and removes its
// socket file when destroyed.
Result<std::unique_ptr<Listener>> listen(const Address& address, const ListenOptions& options = {});

}  // namespace tessera::net
