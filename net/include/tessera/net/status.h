#pragma once

#include <string>
#include <utility>
#include <variant>

namespace tessera::net {

// The outcome of a network operation. Not an exception: a peer that misbehaves is an
// ordinary event for a server, and every caller has to decide what it means for it.
class [[nodiscard]] Status {
 public:
  enum class Code {
    kOk,
    // The peer closed the stream between two messages (or a recording ended): not an error.
    kEndOfStream,
    // The timeout passed before a whole message (or connection) arrived. Nothing is lost:
    // the next call goes on where this one stopped.
    kTimeout,
    // This side closed the connection (or stopped the listener).
    kClosed,
    // Anything else; message() says what was wrong.
    kError,
  };

  Status() = default;
  static Status ok() { return Status(); }
  static Status error(std::string message) { return Status(Code::kError, std::move(message)); }
  static Status end_of_stream() { return Status(Code::kEndOfStream, "end of stream"); }
  static Status timeout() { return Status(Code::kTimeout, "timed out"); }
  static Status closed(std::string message = "closed") {
    return Status(Code::kClosed, std::move(message));
  }

  bool is_ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}

  Code code_ = Code::kOk;
  std::string message_;
};

// A value or the Status that says why there is none (never an ok Status).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit on purpose, like std::expected
  Result(Status status) : v_(std::move(status)) {
    if (std::get<Status>(v_).is_ok()) {
      v_ = Status::error("internal error: Result made from an ok Status without a value");
    }
  }

  bool is_ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return is_ok(); }

  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  // Only meaningful when !is_ok().
  const Status& status() const {
    static const Status kOk;
    return is_ok() ? kOk : std::get<Status>(v_);
  }
  const std::string& error() const { return status().message(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace tessera::net
