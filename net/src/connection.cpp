#include "tessera/net/connection.h"

#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "tessera/log.h"

namespace tessera::net {

namespace {

// Every read fills what is missing of the header or payload being received and spills what
// follows into a staging buffer of this size: several small messages cost one recvmsg, and a
// large payload is read straight into its buffer with the next message's header (and the
// start of its payload) in the same call. Bytes that land in the stage are copied once more,
// so the stage is small next to a large payload: at most this much of each is copied twice.
constexpr std::size_t kStageSize = 16 * 1024;
constexpr std::size_t kFirstPayloadBytes = 64 * 1024;

std::string type_name(std::uint16_t type) {
  if (is_known_message_type(type)) {
    return std::string(message_type_name(static_cast<MessageType>(type)));
  }
  return "type " + std::to_string(type);
}

}  // namespace

struct Connection::Compressor {
  ZSTD_CCtx* ctx = ZSTD_createCCtx();
  ~Compressor() { ZSTD_freeCCtx(ctx); }
};

struct Connection::Decompressor {
  ZSTD_DCtx* ctx = ZSTD_createDCtx();
  ~Decompressor() { ZSTD_freeDCtx(ctx); }
};

Connection::Connection(std::unique_ptr<Transport> transport, ConnectionOptions options)
    : transport_(std::move(transport)),
      options_(options),
      kind_(transport_->kind()),
      peer_(transport_->peer()),
      local_(transport_->is_local()) {
  options_.max_message_length = std::min(options_.max_message_length, kLargestMessageLength);
}

Connection::~Connection() {
  close();
  wipe(tx_key_);
  wipe(rx_key_);
}

void Connection::enable_encryption(const ChannelKey& tx, const ChannelKey& rx) {
  tx_key_ = tx;
  rx_key_ = rx;
  tx_encrypt_ = true;
  rx_encrypt_ = true;
  encrypted_.store(true, std::memory_order_relaxed);
}

ConnectionStats Connection::stats() const {
  ConnectionStats s;
  s.messages_sent = counters_.messages_sent.load(std::memory_order_relaxed);
  s.messages_received = counters_.messages_received.load(std::memory_order_relaxed);
  s.bytes_sent_raw = counters_.bytes_sent_raw.load(std::memory_order_relaxed);
  s.bytes_sent_wire = counters_.bytes_sent_wire.load(std::memory_order_relaxed);
  s.bytes_received_raw = counters_.bytes_received_raw.load(std::memory_order_relaxed);
  s.bytes_received_wire = counters_.bytes_received_wire.load(std::memory_order_relaxed);
  s.messages_sent_compressed = counters_.messages_sent_compressed.load(std::memory_order_relaxed);
  s.messages_received_compressed =
      counters_.messages_received_compressed.load(std::memory_order_relaxed);
  return s;
}

void Connection::close() {
  closed_.store(true, std::memory_order_release);
  transport_->shutdown();
}

Status Connection::close_with(MessageType type, std::string_view text,
                              std::chrono::milliseconds linger) {
  if (is_closed()) return Status::closed();
  Status s = Status::closed("the connection failed while sending");
  if (!send_broken_.load(std::memory_order_acquire)) {
    std::span<const std::byte> payload = std::as_bytes(std::span(text.data(), text.size()));
    s = send_message(type, std::span(&payload, 1));
  }
  close_gracefully(linger);
  return s;
}

void Connection::close_gracefully(std::chrono::milliseconds linger) {
  if (is_closed()) return;
  transport_->shutdown_write();
  Deadline deadline = Clock::now() + linger;
  rx_stage_.resize_discarding(kStageSize);
  // Bounded in bytes as well as time: a peer streaming at full speed must not keep us here.
  std::size_t budget = std::size_t{16} << 20;
  while (budget > 0) {
    std::size_t got = 0;
    Status s = transport_->read_some(rx_stage_.span(), deadline, got);
    if (!s.is_ok()) break;
    budget -= std::min(budget, got);
  }
  close();
}

Status Connection::failure() const {
  std::lock_guard lock(failure_mutex_);
  return Status::error(failure_);
}

Status Connection::fail(const Status& status, bool sending) {
  // Our own close() makes the transport fail too: that is no error of the stream.
  if (is_closed()) return Status::closed();
  {
    std::lock_guard lock(failure_mutex_);
    if (!failed_.load(std::memory_order_relaxed)) {
      failure_ = status.message();
      failed_.store(true, std::memory_order_release);
      log_error("connection " + peer_ + ": " + failure_);
    }
  }
  if (sending) {
    send_broken_.store(true, std::memory_order_release);
    transport_->shutdown();
  }
  return failure();
}

bool Connection::compress(std::span<const std::span<const std::byte>> parts, std::uint64_t total) {
  if (!compressor_) compressor_ = std::make_unique<Compressor>();
  ZSTD_CCtx* ctx = compressor_->ctx;
  if (ctx == nullptr) return false;
  ZSTD_CCtx_reset(ctx, ZSTD_reset_session_only);
  ZSTD_CCtx_setParameter(ctx, ZSTD_c_compressionLevel, options_.zstd_level);
  ZSTD_CCtx_setPledgedSrcSize(ctx, total);
  // Room for the raw size only: output that fills it is not worth sending compressed, and
  // stopping there costs no more than the compression it saves. The buffer has a tag's room
  // more, so that encrypting after compressing never grows (and copies) it.
  tx_wire_.resize_discarding(total + kEncryptionTagSize);
  ZSTD_outBuffer out{tx_wire_.data(), total, 0};
  for (std::span<const std::byte> part : parts) {
    ZSTD_inBuffer in{part.data(), part.size(), 0};
    while (in.pos < in.size) {
      std::size_t r = ZSTD_compressStream2(ctx, &out, &in, ZSTD_e_continue);
      if (ZSTD_isError(r) || out.pos == out.size) return false;
    }
  }
  for (;;) {
    ZSTD_inBuffer none{nullptr, 0, 0};
    std::size_t r = ZSTD_compressStream2(ctx, &out, &none, ZSTD_e_end);
    if (ZSTD_isError(r)) return false;
    if (r == 0) break;
    if (out.pos == out.size) return false;
  }
  if (out.pos >= total) return false;
  tx_wire_.resize(out.pos);
  return true;
}

void Connection::seal(const HeaderBytes& header, std::uint64_t sequence,
                      std::span<const std::span<const std::byte>> parts, std::uint64_t total,
                      bool compressed) {
  std::span<const std::byte> plain;
  if (compressed) {
    const std::size_t body = tx_wire_.size();
    tx_wire_.resize(body + kEncryptionTagSize);
    plain = tx_wire_.span().first(body);
  } else if (parts.size() == 1 && total != 0) {
    // Straight from the caller's memory into the buffer: one pass over the bytes.
    tx_wire_.resize_discarding(total + kEncryptionTagSize);
    plain = parts[0];
  } else {
    // The AEAD takes one contiguous message: the parts are gathered, then encrypted in place.
    tx_wire_.resize_discarding(total + kEncryptionTagSize);
    std::size_t at = 0;
    for (std::span<const std::byte> part : parts) {
      if (!part.empty()) std::memcpy(tx_wire_.data() + at, part.data(), part.size());
      at += part.size();
    }
    plain = tx_wire_.span().first(total);
  }
  ChannelTag tag;
  channel_seal(tx_key_, sequence, header, plain, tx_wire_.data(), tag);
  std::memcpy(tx_wire_.data() + plain.size(), tag.data(), tag.size());
}

Status Connection::send(MessageType type, std::span<const std::span<const std::byte>> parts) {
  if (is_closed()) return Status::closed();
  if (failed_.load(std::memory_order_acquire)) return failure();
  return send_message(type, parts);
}

Status Connection::send_message(MessageType type,
                                std::span<const std::span<const std::byte>> parts) {
  std::uint64_t total = 0;
  for (const auto& part : parts) total += part.size();
  if (total > options_.max_message_length) {
    return Status::error("cannot send a " + std::string(message_type_name(type)) + " of " +
                         std::to_string(total) + " bytes: the limit is " +
                         std::to_string(options_.max_message_length));
  }

  MessageHeader header;
  header.type = static_cast<std::uint16_t>(type);
  header.sequence = tx_sequence_ + 1;
  header.raw_length = static_cast<std::uint32_t>(total);
  header.length = total;
  bool compressed = compress_.load(std::memory_order_relaxed) &&
                    total >= std::max<std::size_t>(options_.compression_threshold, 1) &&
                    compress(parts, total);
  if (compressed) {
    header.flags |= kFlagZstd;
    header.length = tx_wire_.size();
  }
  if (tx_encrypt_) {
    header.flags |= kFlagEncrypted;
    header.length += kEncryptionTagSize;
  }
  HeaderBytes header_bytes = encode_header(header);
  // The header is the AEAD's additional data: its type, lengths and sequence are
  // authenticated with the payload.
  if (tx_encrypt_) seal(header_bytes, header.sequence, parts, total, compressed);

  // The header and up to a few parts fit on the stack; longer lists are rare.
  constexpr std::size_t kInline = 16;
  std::span<const std::byte> inline_parts[kInline + 1];
  std::vector<std::span<const std::byte>> heap_parts;
  std::span<std::span<const std::byte>> wire;
  if (compressed || tx_encrypt_) {
    inline_parts[0] = header_bytes;
    inline_parts[1] = tx_wire_.span();
    wire = std::span(inline_parts, 2);
  } else if (parts.size() <= kInline) {
    inline_parts[0] = header_bytes;
    std::copy(parts.begin(), parts.end(), inline_parts + 1);
    wire = std::span(inline_parts, parts.size() + 1);
  } else {
    heap_parts.reserve(parts.size() + 1);
    heap_parts.push_back(header_bytes);
    heap_parts.insert(heap_parts.end(), parts.begin(), parts.end());
    wire = heap_parts;
  }

  Status s = transport_->write(wire);
  if (!s.is_ok()) {
    if (s.code() == Status::Code::kClosed) return s;
    return fail(s, true);
  }
  ++tx_sequence_;
  counters_.messages_sent.fetch_add(1, std::memory_order_relaxed);
  counters_.bytes_sent_raw.fetch_add(kHeaderSize + total, std::memory_order_relaxed);
  counters_.bytes_sent_wire.fetch_add(kHeaderSize + header.length, std::memory_order_relaxed);
  if (compressed) counters_.messages_sent_compressed.fetch_add(1, std::memory_order_relaxed);
  return Status::ok();
}

Status Connection::send(MessageType type, std::span<const std::byte> payload) {
  return send(type, std::span(&payload, 1));
}

Status Connection::send_text(MessageType type, std::string_view text) {
  return send(type, std::as_bytes(std::span(text.data(), text.size())));
}

Status Connection::fill(std::span<std::byte> dest, std::size_t& got, Deadline deadline) {
  while (got < dest.size()) {
    if (rx_stage_begin_ < rx_stage_end_) {
      std::size_t n = std::min(dest.size() - got, rx_stage_end_ - rx_stage_begin_);
      std::memcpy(dest.data() + got, rx_stage_.data() + rx_stage_begin_, n);
      rx_stage_begin_ += n;
      got += n;
      continue;
    }
    if (rx_stage_.size() != kStageSize) rx_stage_.resize_discarding(kStageSize);
    const std::size_t want = dest.size() - got;
    std::size_t n = 0;
    Status s = transport_->read_some(dest.subspan(got), rx_stage_.span(), deadline, n);
    if (!s.is_ok()) return s;
    if (n <= want) {
      got += n;
    } else {
      got = dest.size();
      rx_stage_begin_ = 0;
      rx_stage_end_ = n - want;
    }
  }
  return Status::ok();
}

Status Connection::receive(Message& out, std::optional<std::chrono::milliseconds> timeout) {
  auto fail_rx = [this](const Status& status) { return fail(status, false); };
  auto ended = [this] {
    return std::string(kind_ == TransportKind::kFile ? "the recording ends"
                                                     : "the peer closed the connection");
  };
  if (is_closed()) return Status::closed();
  if (failed_.load(std::memory_order_acquire)) return failure();
  Deadline deadline;
  if (timeout) deadline = Clock::now() + *timeout;

  if (rx_phase_ == RxPhase::kHeader) {
    Status s = fill(rx_header_bytes_, rx_header_got_, deadline);
    if (!s.is_ok()) {
      if (s.code() == Status::Code::kEndOfStream) {
        if (rx_header_got_ == 0) return s;
        return fail_rx(Status::error(ended() + " inside a message header (" +
                                     std::to_string(rx_header_got_) + " of " +
                                     std::to_string(kHeaderSize) + " bytes)"));
      }
      if (s.code() == Status::Code::kTimeout || s.code() == Status::Code::kClosed) return s;
      return fail_rx(s);
    }
    rx_header_ = decode_header(rx_header_bytes_);
    if (Status v = validate_header(rx_header_, options_.max_message_length, rx_sequence_ + 1);
        !v.is_ok()) {
      return fail_rx(v);
    }
    const bool encrypted = (rx_header_.flags & kFlagEncrypted) != 0;
    if (encrypted != rx_encrypt_) {
      return fail_rx(Status::error(
          std::string(encrypted ? "encrypted " : "unencrypted ") + type_name(rx_header_.type) +
          " message (sequence " + std::to_string(rx_header_.sequence) + ") from " + peer_ +
          (encrypted ? " on a connection whose handshake agreed on no encryption"
                     : " on an encrypted connection: refused")));
    }
    rx_phase_ = RxPhase::kPayload;
    rx_payload_got_ = 0;
    // `out` brings back the buffer of the caller's last message, which it is done with:
    // receiving into that same memory again keeps one buffer warm in the cache instead of
    // two taking turns (the swap at the end hands it back filled).
    std::swap(rx_payload_, out.payload);
    // The header alone does not get its whole length: a peer that names 64 MiB and sends a
    // few bytes would otherwise make every connection hold that much. What the buffer
    // already has (a warm one) or 64 KiB is filled first, and the buffer doubles as bytes
    // arrive, so memory follows what was received (at most twice it).
    Buffer& first = (rx_header_.flags & kFlagZstd) != 0 ? rx_compressed_ : rx_payload_;
    first.resize_discarding(std::min<std::uint64_t>(
        rx_header_.length, std::max<std::size_t>(first.capacity(), kFirstPayloadBytes)));
  }

  const bool compressed = (rx_header_.flags & kFlagZstd) != 0;
  const bool encrypted = (rx_header_.flags & kFlagEncrypted) != 0;
  Buffer& wire = compressed ? rx_compressed_ : rx_payload_;
  for (;;) {
    Status s = fill(wire.span(), rx_payload_got_, deadline);
    if (!s.is_ok()) {
      if (s.code() == Status::Code::kEndOfStream) {
        return fail_rx(Status::error(ended() + " inside a " + type_name(rx_header_.type) +
                                     " message (" + std::to_string(rx_payload_got_) + " of " +
                                     std::to_string(rx_header_.length) + " payload bytes)"));
      }
      if (s.code() == Status::Code::kTimeout || s.code() == Status::Code::kClosed) return s;
      return fail_rx(s);
    }
    if (wire.size() == rx_header_.length) break;
    wire.resize(std::min<std::uint64_t>(rx_header_.length, std::uint64_t{wire.size()} * 2));
  }

  if (encrypted) {
    // Decrypted in place, where it was received; nothing of it is looked at before the tag
    // has been checked (a forged zstd frame never reaches the decoder).
    const std::size_t body = wire.size() - kEncryptionTagSize;
    std::span<const std::byte, kEncryptionTagSize> tag(wire.data() + body, kEncryptionTagSize);
    if (!channel_open(rx_key_, rx_header_.sequence, rx_header_bytes_, wire.span().first(body),
                      tag)) {
      return fail_rx(Status::error("message authentication failed: " + type_name(rx_header_.type) +
                                   " message (sequence " + std::to_string(rx_header_.sequence) +
                                   ", " + std::to_string(rx_header_.length) + " bytes) from " +
                                   peer_ + " was altered on the way or sealed with another key"));
    }
    wire.resize(body);
  }

  if (compressed) {
    if (!decompressor_) decompressor_ = std::make_unique<Decompressor>();
    if (decompressor_->ctx == nullptr) return fail_rx(Status::error("out of memory for zstd"));
    rx_payload_.resize_discarding(rx_header_.raw_length);
    std::size_t n = ZSTD_decompressDCtx(decompressor_->ctx, rx_payload_.data(), rx_payload_.size(),
                                        rx_compressed_.data(), rx_compressed_.size());
    if (ZSTD_isError(n)) {
      return fail_rx(Status::error("bad zstd payload in a " + type_name(rx_header_.type) +
                                   " message (raw length " + std::to_string(rx_header_.raw_length) +
                                   "): " + ZSTD_getErrorName(n)));
    }
    if (n != rx_header_.raw_length) {
      return fail_rx(Status::error(
          "zstd payload of a " + type_name(rx_header_.type) + " message decompressed to " +
          std::to_string(n) + " bytes, the header says " + std::to_string(rx_header_.raw_length)));
    }
  }

  out.type = static_cast<MessageType>(rx_header_.type);
  out.sequence = rx_header_.sequence;
  out.wire_length = rx_header_.length;
  out.compressed = compressed;
  out.encrypted = encrypted;
  // Swapping hands the caller the payload without a copy and keeps its old memory for the
  // next message.
  std::swap(out.payload, rx_payload_);
  rx_payload_.clear();
  rx_phase_ = RxPhase::kHeader;
  rx_header_got_ = 0;
  ++rx_sequence_;
  counters_.messages_received.fetch_add(1, std::memory_order_relaxed);
  counters_.bytes_received_raw.fetch_add(kHeaderSize + out.payload.size(),
                                         std::memory_order_relaxed);
  counters_.bytes_received_wire.fetch_add(kHeaderSize + rx_header_.length,
                                          std::memory_order_relaxed);
  if (compressed) counters_.messages_received_compressed.fetch_add(1, std::memory_order_relaxed);
  return Status::ok();
}

Result<std::unique_ptr<Connection>> connect(const Address& address,
                                            const ConnectionOptions& options) {
  auto transport = connect_transport(address, options.connect_timeout);
  if (!transport) return transport.status();
  return std::make_unique<Connection>(std::move(*transport), options);
}

Result<std::unique_ptr<Connection>> connect(std::string_view address,
                                            const ConnectionOptions& options) {
  auto parsed = parse_address(address);
  if (!parsed) return parsed.status();
  return connect(*parsed, options);
}

Result<std::unique_ptr<Connection>> open_replay(const std::string& path,
                                                const ConnectionOptions& options) {
  auto transport = open_recording(path);
  if (!transport) return transport.status();
  return std::make_unique<Connection>(std::move(*transport), options);
}

Result<std::pair<std::unique_ptr<Connection>, std::unique_ptr<Connection>>> connection_pair(
    const ConnectionOptions& options) {
  auto pair = transport_pair();
  if (!pair) return pair.status();
  return std::make_pair(std::make_unique<Connection>(std::move(pair->first), options),
                        std::make_unique<Connection>(std::move(pair->second), options));
}

}  // namespace tessera::net
