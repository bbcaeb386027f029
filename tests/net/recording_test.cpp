#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>

#include "tessera/net/connection.h"
#include "test_util.h"

namespace tessera::net {
namespace {

using namespace std::chrono_literals;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void spit(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(Recording, RecordsAndReplaysInOrder) {
  testing::TempDir dir;
  std::string path = dir.file("rec.tsr");
  auto bulk = testing::random_payload(300000, 4);
  auto squeezable = testing::repetitive_payload(200000);
  {
    auto writer = connect("file://" + path);
    ASSERT_TRUE(writer) << writer.error();
    EXPECT_EQ((*writer)->kind(), TransportKind::kFile);
    EXPECT_TRUE((*writer)->is_local());
    ASSERT_TRUE((*writer)->send_text(MessageType::kHello, "hello").is_ok());
    std::span<const std::byte> parts[] = {testing::bytes_of("head:"), bulk};
    ASSERT_TRUE((*writer)->send(MessageType::kCommands, parts).is_ok());
    // A recording keeps what went on the wire, compressed payloads included.
    (*writer)->set_compression(true);
    ASSERT_TRUE((*writer)->send(MessageType::kCommands, squeezable).is_ok());
    ASSERT_TRUE((*writer)->send_text(MessageType::kBye, "").is_ok());
    Message m;
    EXPECT_EQ((*writer)->receive(m).code(), Status::Code::kEndOfStream);
  }
  std::string file = slurp(path);
  ASSERT_GE(file.size(), 16u);
  EXPECT_EQ(file.substr(0, 8), "TSRAREC1");
  EXPECT_EQ(file.substr(8, 8), std::string("\x01\x00\x00\x00\x00\x00\x00\x00", 8));
  EXPECT_EQ(file.substr(16, 4), "TSRA");

  auto reader = open_replay(path);
  ASSERT_TRUE(reader) << reader.error();
  Message m;
  ASSERT_TRUE((*reader)->receive(m).is_ok());
  EXPECT_EQ(m.type, MessageType::kHello);
  EXPECT_EQ(m.text(), "hello");
  ASSERT_TRUE((*reader)->receive(m).is_ok());
  EXPECT_EQ(m.type, MessageType::kCommands);
  ASSERT_EQ(m.payload.size(), 5 + bulk.size());
  EXPECT_EQ(std::memcmp(m.payload.data(), "head:", 5), 0);
  EXPECT_EQ(std::memcmp(m.payload.data() + 5, bulk.data(), bulk.size()), 0);
  ASSERT_TRUE((*reader)->receive(m).is_ok());
  EXPECT_TRUE(m.compressed);
  ASSERT_EQ(m.payload.size(), squeezable.size());
  EXPECT_EQ(std::memcmp(m.payload.data(), squeezable.data(), squeezable.size()), 0);
  ASSERT_TRUE((*reader)->receive(m).is_ok());
  EXPECT_EQ(m.type, MessageType::kBye);
  EXPECT_EQ(m.sequence, 4u);
  EXPECT_EQ((*reader)->receive(m).code(), Status::Code::kEndOfStream);
  // What a replaying server answers goes nowhere.
  EXPECT_TRUE((*reader)->send_text(MessageType::kReply, "ignored").is_ok());
}

TEST(Recording, ForeignFilesAreRefused) {
  testing::TempDir dir;
  std::string path = dir.file("x");
  spit(path, "#!/bin/sh\necho this is not a recording\n");
  auto r = open_replay(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), path + " is not a Tessera recording (it does not start with \"TSRAREC1\")");

  spit(path, "");
  r = open_replay(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("is not a Tessera recording"), std::string::npos);

  spit(path, std::string("TSRAREC1\x02\x00\x00\x00\x00\x00\x00\x00", 16));
  r = open_replay(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(),
            "the recording " + path + " is of protocol version 2; this build reads version 1");

  spit(path, "TSRAREC1\x01");
  r = open_replay(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("truncated inside its file header"), std::string::npos);

  r = open_replay(dir.file("missing.tsr"));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("cannot open the recording"), std::string::npos);
}

TEST(Recording, TruncatedRecordingIsAnError) {
  testing::TempDir dir;
  std::string path = dir.file("rec.tsr");
  {
    auto writer = connect("file://" + path);
    ASSERT_TRUE(writer) << writer.error();
    ASSERT_TRUE((*writer)->send_text(MessageType::kCommands, "complete").is_ok());
    ASSERT_TRUE((*writer)->send_text(MessageType::kCommands, "cut short").is_ok());
  }
  std::string file = slurp(path);
  spit(path, file.substr(0, file.size() - 3));
  auto reader = open_replay(path);
  ASSERT_TRUE(reader) << reader.error();
  Message m;
  ASSERT_TRUE((*reader)->receive(m).is_ok());
  EXPECT_EQ(m.text(), "complete");
  EXPECT_EQ((*reader)->receive(m).message(),
            "the recording ends inside a COMMANDS message (6 of 9 payload bytes)");
}

TEST(Recording, WriterErrorsSayWhy) {
  auto w = connect("file:///tmp/tsra-net-no-such-dir/rec.tsr");
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().find("cannot create the recording /tmp/tsra-net-no-such-dir/rec.tsr"),
            std::string::npos);
}

}  // namespace
}  // namespace tessera::net
