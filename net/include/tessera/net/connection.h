#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "tessera/net/address.h"
#include "tessera/net/buffer.h"
#include "tessera/net/crypto.h"
#include "tessera/net/message.h"
#include "tessera/net/status.h"
#include "tessera/net/transport.h"

namespace tessera::net {

struct ConnectionOptions {
  // Largest payload accepted from the peer and allowed in a send, before and after
  // compression. At most kLargestMessageLength.
  std::uint64_t max_message_length = kDefaultMaxMessageLength;
  // Payloads shorter than this travel uncompressed even when compression is on: a small
  // command buffer gains little and pays zstd's per-frame cost.
  std::size_t compression_threshold = 4096;
  int zstd_level = 1;
  std::chrono::milliseconds connect_timeout{10000};
};

// Counters since the connection was made. "raw" is before compression (what the caller
// sent or receives), "wire" is what travelled; both include the 32-byte headers.
struct ConnectionStats {
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_received = 0;
  std::uint64_t bytes_sent_raw = 0;
  std::uint64_t bytes_sent_wire = 0;
  std::uint64_t bytes_received_raw = 0;
  std::uint64_t bytes_received_wire = 0;
  std::uint64_t messages_sent_compressed = 0;
  std::uint64_t messages_received_compressed = 0;
};

// One peer: framing, sequence numbers, validation, compression and encryption over a
// Transport.
//
// Threads: at most one thread sending and one thread receiving at a time (they may be two
// different threads working at once). close(), stats(), peer(), kind(), is_local(),
// compression() and encryption() may be called from any thread at any time;
// set_compression() between sends; enable_encryption() while no thread sends or receives.
// close() from another thread is how a blocked receive or send is woken.
//
// Errors: any failure of the stream (a malformed or out-of-sequence header, a truncated
// message, bad compressed data, a message that fails authentication or comes unencrypted
// once encryption is on, an I/O error) is logged with the peer and what was wrong,
// and is returned by that call and every later send and receive. A failed send closes the
// connection at once. After a failed receive nothing more is read, but the sending half
// stays open until the owner ends the connection, so that it can tell the peer why with
// close_with(REFUSED or ERROR, reason); close() and the destructor end it too. A send refused
// before anything was written (a payload over the limit) leaves the connection usable.
class Connection {
 public:
  explicit Connection(std::unique_ptr<Transport> transport, ConnectionOptions options = {});
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Sends one message whose payload is the concatenation of `parts`, without copying them
  // together (one sendmsg with the header and every part), unless it is compressed or
  // encrypted: then the payload goes through one buffer of the connection's.
  Status send(MessageType type, std::span<const std::span<const std::byte>> parts);
  Status send(MessageType type, std::span<const std::byte> payload);
  Status send_text(MessageType type, std::string_view text);

  // Waits for the next whole message. kEndOfStream when the peer closed between messages,
  // kTimeout when `timeout` passed first (a partly received message is kept, and the next
  // call goes on with it), kClosed after close(). `out.payload`'s memory is reused.
  Status receive(Message& out, std::optional<std::chrono::milliseconds> timeout = std::nullopt);

  // Ends the connection now: wakes a thread blocked in send or receive, later calls return
  // kClosed. The descriptor is released by the destructor.
  void close();
  // Sends one last message (even after a failed receive, if sending still works), then
  // close_gracefully(). For a server ending a peer with REFUSED or ERROR and the reason.
  Status close_with(MessageType type, std::string_view text,
                    std::chrono::milliseconds linger = std::chrono::milliseconds(250));
  // Stops sending (the peer sees the end of the stream after what was sent), then reads and
  // discards what the peer still sends, without decoding it, until it closes or `linger`
  // passes, then close(). Without this a peer that is still writing may get a reset and
  // lose the last message. Not while another thread is receiving.
  void close_gracefully(std::chrono::milliseconds linger = std::chrono::milliseconds(250));
  bool is_closed() const { return closed_.load(std::memory_order_acquire); }

  // zstd for what this side sends (flag bit 0). Received compressed payloads are always
  // decoded. Off until the handshake agrees on it.
  void set_compression(bool on) { compress_.store(on, std::memory_order_relaxed); }
  bool compression() const { return compress_.load(std::memory_order_relaxed); }

  // From now on every message sent is encrypted with `tx` and every message received must be
  // encrypted with `rx` (docs/wire-format.md, "Encryption"). For good: there is no way back
  // to plain text. client_handshake and server_handshake call it once WELCOME has agreed.
  void enable_encryption(const ChannelKey& tx, const ChannelKey& rx);
  bool encryption() const { return encrypted_.load(std::memory_order_relaxed); }

  TransportKind kind() const { return kind_; }
  const std::string& peer() const { return peer_; }
  // Compression does not pay on this machine (loopback tcp, unix, files): see
  // docs/wire-format.md. Clients pass !is_local() as wants_zstd by default.
  bool is_local() const { return local_; }
  const ConnectionOptions& options() const { return options_; }
  ConnectionStats stats() const;
  // The memory the receiving side holds for a message in progress (receiver's thread only):
  // it follows the bytes received, not the length a header claims.
  std::size_t receive_buffer_bytes() const {
    return rx_payload_.capacity() + rx_compressed_.capacity();
  }

 private:
  struct Counters {
    std::atomic<std::uint64_t> messages_sent{0}, messages_received{0};
    std::atomic<std::uint64_t> bytes_sent_raw{0}, bytes_sent_wire{0};
    std::atomic<std::uint64_t> bytes_received_raw{0}, bytes_received_wire{0};
    std::atomic<std::uint64_t> messages_sent_compressed{0}, messages_received_compressed{0};
  };
  enum class RxPhase { kHeader, kPayload };
  struct Compressor;
  struct Decompressor;

  Status send_message(MessageType type, std::span<const std::span<const std::byte>> parts);
  // Records the first failure and logs it. A send failure also shuts the transport down.
  Status fail(const Status& status, bool sending);
  Status failure() const;
  Status fill(std::span<std::byte> dest, std::size_t& got, Deadline deadline);
  // Compresses `parts` into tx_wire_ (with room after it for a tag); false when that would not
  // be smaller.
  bool compress(std::span<const std::span<const std::byte>> parts, std::uint64_t total);
  // Encrypts the payload (tx_wire_ when `compressed`, else `parts`) into tx_wire_, tag last;
  // `header` is the message's, already marked encrypted.
  void seal(const HeaderBytes& header, std::uint64_t sequence,
            std::span<const std::span<const std::byte>> parts, std::uint64_t total,
            bool compressed);

  std::unique_ptr<Transport> transport_;
  ConnectionOptions options_;
  TransportKind kind_;
  std::string peer_;
  bool local_;
  std::atomic<bool> closed_{false};
  std::atomic<bool> compress_{false};
  std::atomic<bool> encrypted_{false};
  std::atomic<bool> failed_{false};
  std::atomic<bool> send_broken_{false};
  mutable std::mutex failure_mutex_;
  std::string failure_;  // guarded by failure_mutex_
  Counters counters_;

  // Sender side.
  std::uint64_t tx_sequence_ = 0;
  // What goes on the wire in place of the caller's parts: the compressed and/or encrypted
  // payload.
  Buffer tx_wire_;
  bool tx_encrypt_ = false;
  ChannelKey tx_key_{};
  std::unique_ptr<Compressor> compressor_;
  // Receiver side.
  std::uint64_t rx_sequence_ = 0;
  bool rx_encrypt_ = false;
  ChannelKey rx_key_{};
  RxPhase rx_phase_ = RxPhase::kHeader;
  HeaderBytes rx_header_bytes_{};
  std::size_t rx_header_got_ = 0;
  MessageHeader rx_header_;
  Buffer rx_payload_;
  Buffer rx_compressed_;
  std::size_t rx_payload_got_ = 0;
  Buffer rx_stage_;
  std::size_t rx_stage_begin_ = 0;
  std::size_t rx_stage_end_ = 0;
  std::unique_ptr<Decompressor> decompressor_;
};

// Connects to `address` (tcp, unix; file creates a recording, null swallows everything).
Result<std::unique_ptr<Connection>> connect(const Address& address,
                                            const ConnectionOptions& options = {});
Result<std::unique_ptr<Connection>> connect(std::string_view address,
                                            const ConnectionOptions& options = {});
// Reads back a recording made through a file: address, message by message.
Result<std::unique_ptr<Connection>> open_replay(const std::string& path,
                                                const ConnectionOptions& options = {});
// Two connections joined by a socketpair, for tests and in-process use.
Result<std::pair<std::unique_ptr<Connection>, std::unique_ptr<Connection>>> connection_pair(
    const ConnectionOptions& options = {});

}  // namespace tessera::net
