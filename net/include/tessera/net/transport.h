#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "tessera/net/address.h"
#include "tessera/net/status.h"

namespace tessera::net {

using Clock = std::chrono::steady_clock;
// No value: wait as long as it takes.
using Deadline = std::optional<Clock::time_point>;

// A byte stream under a Connection. Implementations: tcp and unix sockets, a recording file
// (writer or reader), null. Like Connection, a transport has at most one thread writing and
// one reading at a time; shutdown() may come from any thread.
class Transport {
 public:
  virtual ~Transport() = default;

  virtual TransportKind kind() const = 0;
  // Who is on the other side, for logs: "tcp 127.0.0.1:41234", "unix /tmp/x.sock pid 123".
  virtual std::string peer() const = 0;
  // The peer is on this machine (loopback tcp, unix, a file): compressing costs more time
  // than the bytes it saves.
  virtual bool is_local() const = 0;

  // Writes every byte of every part, in order, before returning. Blocks until done, failed,
  // or shutdown() (which makes it return Status::closed()).
  virtual Status write(std::span<const std::span<const std::byte>> parts) = 0;
  // Reads at least one byte and at most buffer.size() into `buffer`, setting `got`.
  // kEndOfStream when the peer has closed and nothing is left, kTimeout at the deadline.
  virtual Status read_some(std::span<std::byte> buffer, Deadline deadline, std::size_t& got) = 0;
  // The same into `buffer` and then on into `spill`, in one system call where the transport
  // can: the end of one message straight into its payload and the start of the next into a
  // staging buffer. `got` counts the bytes of both. By default only `buffer` is filled.
  virtual Status read_some(std::span<std::byte> buffer, std::span<std::byte> /*spill*/,
                           Deadline deadline, std::size_t& got) {
    return read_some(buffer, deadline, got);
  }

  // Tells the peer nothing more will be written, keeping the reading side open.
  virtual void shutdown_write() {}
  // Wakes any thread blocked in write or read_some; every later call returns
  // Status::closed(). Idempotent, callable from any thread. The descriptor itself is only
  // released by the destructor, so a thread still inside a call never sees it reused.
  virtual void shutdown() = 0;
};

// Connects a tcp or unix address (TCP_NODELAY on tcp); a file address creates a recording
// (create_recording), null: gives the null transport. Every descriptor is close-on-exec.
Result<std::unique_ptr<Transport>> connect_transport(const Address& address,
                                                     std::chrono::milliseconds timeout);
// Wraps a connected stream socket, taking ownership of `fd`.
std::unique_ptr<Transport> make_socket_transport(int fd, TransportKind kind, std::string peer,
                                                 bool local);
// Two connected unix stream sockets, for tests and in-process pipelines.
Result<std::pair<std::unique_ptr<Transport>, std::unique_ptr<Transport>>> transport_pair();

// Recordings (see docs/wire-format.md, "Recordings"). The writer truncates `path` and writes
// the file header; everything sent afterwards is appended as it would go on the wire, and
// receiving sees the end of the stream at once. The reader checks the file header and yields
// the bytes after it; what is sent to it is discarded, so a server replays a recording
// through its ordinary code.
inline constexpr std::string_view kRecordingMagic = "TSRAREC1";
inline constexpr std::size_t kRecordingHeaderSize = 16;
Result<std::unique_ptr<Transport>> create_recording(const std::string& path);
Result<std::unique_ptr<Transport>> open_recording(const std::string& path);

std::unique_ptr<Transport> make_null_transport();

}  // namespace tessera::net
