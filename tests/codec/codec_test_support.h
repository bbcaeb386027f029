#pragma once

#include <cstring>
#include <string>
#include <vector>

#include "tessera/dispatch/tables.h"
#include "tessera/packer/packer.h"
#include "tessera/unpacker/unpacker.h"

namespace tessera::codec_test {

// Keeps every payload a packer sends, as one byte string per payload.
class CaptureSink : public packer::Sink {
 public:
  void send_commands(std::span<const std::span<const std::byte>> parts) override {
    std::vector<std::byte> p;
    for (auto s : parts) p.insert(p.end(), s.begin(), s.end());
    payloads.push_back(std::move(p));
  }
  std::vector<std::vector<std::byte>> payloads;
};

class NoReplies : public unpacker::ReplySink {
 public:
  void send_reply(std::span<const std::byte> p) override {
    replies.emplace_back(p.begin(), p.end());
  }
  std::vector<std::vector<std::byte>> replies;
};

inline std::vector<unsigned char> pattern(std::uint64_t n) {
  std::vector<unsigned char> v(n >= codec::kTooBig ? 0 : n);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<unsigned char>(i * 7 + 1);
  return v;
}

void install_repack(DispatchTable& t, packer::Packer* pk);

// Packs into `first`, decodes into a table that packs again into `second`, compares.
class RoundTrip {
 public:
  RoundTrip() : first_(a_), second_(b_) {
    fill_zero(table_);
    install_repack(table_, &second_);
    // The trip tests the generated codec, so the hand-written protocol decoders that would
    // call GL to check bindings are swapped back for the generated ones.
    for (std::size_t i = 0; i < kCommandCount; ++i)
      if (unpacker::kGeneratedDecoders[i])
        unpacker_.set_decoder(i, unpacker::kGeneratedDecoders[i]);
  }
  packer::Packer& first() { return first_; }
  void check(const char* name) {
    first_.flush();
    std::string error;
    for (const auto& p : a_.payloads) {
      if (!unpacker_.decode(p, table_, replies_, &error)) failures.push_back(error);
    }
    second_.flush();
    auto joined = [](const CaptureSink& s) {
      std::vector<std::byte> all;
      for (const auto& p : s.payloads) all.insert(all.end(), p.begin(), p.end());
      return all;
    };
    if (joined(a_) != joined(b_))
      failures.push_back(std::string(name) + ": bytes differ after the trip");
    if (a_.payloads.empty()) failures.push_back(std::string(name) + ": nothing was packed");
    a_.payloads.clear();
    b_.payloads.clear();
  }
  std::vector<std::string> failures;

 private:
  CaptureSink a_, b_;
  packer::Packer first_, second_;
  unpacker::Unpacker unpacker_;
  NoReplies replies_;
  DispatchTable table_{};
};

int run_all(RoundTrip& rt);
extern const int kRoundTripCases;

}  // namespace tessera::codec_test
