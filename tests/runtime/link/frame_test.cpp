// The link's frame format, key files and payloads (docs/link.md).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "link/frame.h"
#include "link/key.h"
#include "link/payload.h"

namespace fl = fms::link;

namespace {

fl::Key counting_key() {
  fl::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i);
  return k;
}

// The worked example of docs/link.md, copied from the page byte for byte (not produced by the
// encoder): key 00..1f, a command on link 0x01020304, counter 1, payload {"op":"ping"}.
const std::vector<std::uint8_t> kDocFrame = {
    0x3d, 0x00, 0x00, 0x00, 0x01, 0x01, 0x00, 0x00, 0x04, 0x03, 0x02, 0x01, 0x01,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x7b, 0x22, 0x6f, 0x70, 0x22, 0x3a,
    0x22, 0x70, 0x69, 0x6e, 0x67, 0x22, 0x7d, 0x6f, 0xd7, 0x75, 0x12, 0x94, 0x68,
    0x60, 0x10, 0x37, 0x4e, 0x17, 0x1c, 0xd2, 0x79, 0x1f, 0x62, 0x5a, 0x17, 0xa5,
    0xd0, 0x72, 0x87, 0xcd, 0x87, 0x67, 0x6a, 0xae, 0x85, 0xfc, 0xff, 0xa3, 0x09,
};

fl::Frame command(std::uint32_t link, std::uint64_t counter, std::string payload) {
  fl::Frame f;
  f.type = fl::FrameType::kCommand;
  f.link_id = link;
  f.counter = counter;
  f.payload = std::move(payload);
  return f;
}

std::filesystem::path temp_dir() {
  const auto dir =
      std::filesystem::temp_directory_path() / ("fms_link_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

std::string write_file(const std::string& name, const std::string& text, mode_t mode) {
  const std::string path = (temp_dir() / name).string();
  std::filesystem::remove(path);
  std::ofstream(path) << text;
  ::chmod(path.c_str(), mode);
  return path;
}

}  // namespace

TEST(Frame, TheHandBuiltFrameOfTheDocsParsesAndTheEncoderMakesTheSameBytes) {
  fl::Frame f;
  const fl::ParseResult r = fl::parse(counting_key(), kDocFrame, f);
  ASSERT_EQ(r.status, fl::ParseStatus::kFrame) << r.error;
  EXPECT_EQ(r.consumed, kDocFrame.size());
  EXPECT_EQ(f.type, fl::FrameType::kCommand);
  EXPECT_EQ(f.link_id, 0x01020304u);
  EXPECT_EQ(f.counter, 1u);
  EXPECT_EQ(f.payload, R"({"op":"ping"})");
  EXPECT_EQ(fl::encode(counting_key(), f), kDocFrame);
}

TEST(Frame, RoundTripsEveryTypeAndPayloadSize) {
  const fl::Key key = counting_key();
  for (fl::FrameType t : {fl::FrameType::kCommand, fl::FrameType::kHello, fl::FrameType::kReply,
                          fl::FrameType::kTelemetry}) {
    for (std::size_t n :
         {std::size_t{0}, std::size_t{1}, std::size_t{1000}, fl::kMaxPayloadBytes}) {
      fl::Frame f;
      f.type = t;
      f.link_id = 0xdeadbeef;
      f.counter = 0x0102030405060708ull;
      f.payload.assign(n, 'x');
      const auto bytes = fl::encode(key, f);
      ASSERT_EQ(bytes.size(), fl::kMinFrameBytes + n);
      fl::Frame g;
      const fl::ParseResult r = fl::parse(key, bytes, g);
      ASSERT_EQ(r.status, fl::ParseStatus::kFrame) << r.error;
      EXPECT_EQ(g.type, t);
      EXPECT_EQ(g.link_id, f.link_id);
      EXPECT_EQ(g.counter, f.counter);
      EXPECT_EQ(g.payload, f.payload);
    }
  }
  fl::Frame big = command(1, 1, std::string(fl::kMaxPayloadBytes + 1, 'x'));
  EXPECT_THROW(fl::encode(key, big), std::length_error);
}

TEST(Frame, ATagUnderAnotherKeyOrAnyFlippedBitIsRefused) {
  const auto bytes = fl::encode(counting_key(), command(7, 3, R"({"op":"status"})"));
  fl::Key other = counting_key();
  other[31] ^= 1;
  fl::Frame f;
  fl::ParseResult r = fl::parse(other, bytes, f);
  EXPECT_EQ(r.status, fl::ParseStatus::kBadTag);
  EXPECT_EQ(r.consumed, bytes.size());
  EXPECT_NE(r.error.find("tag does not verify"), std::string::npos);
  // Past the length, version and flags every bit is covered by the tag.
  for (std::size_t i = 8; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; bit += 3) {
      auto altered = bytes;
      altered[i] ^= static_cast<std::uint8_t>(1 << bit);
      r = fl::parse(counting_key(), altered, f);
      EXPECT_EQ(r.status, fl::ParseStatus::kBadTag) << "byte " << i << " bit " << bit;
    }
  }
}

TEST(Frame, LengthVersionAndFlagsAreCheckedBeforeTheRestArrives) {
  const fl::Key key = counting_key();
  fl::Frame f;
  // Four bytes claiming 1 GiB are refused at once: nothing waits for (or buffers) the rest.
  const std::vector<std::uint8_t> huge = {0x00, 0x00, 0x00, 0x40};
  fl::ParseResult r = fl::parse(key, huge, f);
  EXPECT_EQ(r.status, fl::ParseStatus::kMalformed);
  EXPECT_NE(r.error.find("frame length 1073741824 outside 48..1048572"), std::string::npos)
      << r.error;
  const std::vector<std::uint8_t> tiny = {47, 0, 0, 0};
  EXPECT_EQ(fl::parse(key, tiny, f).status, fl::ParseStatus::kMalformed);
  const std::vector<std::uint8_t> just_over = {0xfd, 0xff, 0x0f, 0x00};  // 1048573
  EXPECT_EQ(fl::parse(key, just_over, f).status, fl::ParseStatus::kMalformed);
  const std::vector<std::uint8_t> at_limit = {0xfc, 0xff, 0x0f, 0x00};  // 1048572
  EXPECT_EQ(fl::parse(key, at_limit, f).status, fl::ParseStatus::kNeedMore);
  const std::vector<std::uint8_t> version2 = {61, 0, 0, 0, 2, 1};
  r = fl::parse(key, version2, f);
  EXPECT_EQ(r.status, fl::ParseStatus::kMalformed);
  EXPECT_NE(r.error.find("unknown frame version 2"), std::string::npos);
  const std::vector<std::uint8_t> flags = {61, 0, 0, 0, 1, 1, 0, 1};
  EXPECT_EQ(fl::parse(key, flags, f).status, fl::ParseStatus::kMalformed);
  // "GET / HTTP/1.1" reads as a length of 542 393 671.
  const std::string http = "GET / HTTP/1.1\r\n";
  r = fl::parse(key, std::span(reinterpret_cast<const std::uint8_t*>(http.data()), http.size()), f);
  EXPECT_EQ(r.status, fl::ParseStatus::kMalformed);
  // Every prefix of a good frame is kNeedMore, never an error.
  for (std::size_t cut = 0; cut < kDocFrame.size(); ++cut)
    EXPECT_EQ(fl::parse(key, std::span(kDocFrame).first(cut), f).status, fl::ParseStatus::kNeedMore)
        << cut;
}

TEST(FrameReader, ReassemblesFramesFedInAnyPieces) {
  const fl::Key key = counting_key();
  std::vector<std::uint8_t> stream;
  for (std::uint64_t i = 1; i <= 20; ++i) {
    const auto b = fl::encode(key, command(5, i, std::string(i * 37, 'a' + i % 26)));
    stream.insert(stream.end(), b.begin(), b.end());
  }
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    fl::FrameReader reader(key);
    std::uint64_t expect = 1;
    std::size_t at = 0;
    while (at < stream.size()) {
      const std::size_t n = std::min<std::size_t>(stream.size() - at, 1 + rng() % 300);
      reader.feed(std::span(stream).subspan(at, n));
      at += n;
      fl::Frame f;
      for (fl::ParseResult r = reader.next(f); r.status != fl::ParseStatus::kNeedMore;
           r = reader.next(f)) {
        ASSERT_EQ(r.status, fl::ParseStatus::kFrame) << r.error;
        EXPECT_EQ(f.counter, expect);
        EXPECT_EQ(f.payload.size(), expect * 37);
        ++expect;
      }
    }
    EXPECT_EQ(expect, 21u);
    EXPECT_FALSE(reader.mid_frame());
  }
}

TEST(FrameReader, SkipsABadTagFrameAndStopsDeadOnGarbage) {
  const fl::Key key = counting_key();
  fl::Key wrong = key;
  wrong[0] ^= 0xff;
  fl::FrameReader reader(key);
  const auto bad = fl::encode(wrong, command(1, 1, "{}"));
  const auto good = fl::encode(key, command(1, 2, "{}"));
  reader.feed(bad);
  reader.feed(good);
  fl::Frame f;
  EXPECT_EQ(reader.next(f).status, fl::ParseStatus::kBadTag);
  ASSERT_EQ(reader.next(f).status, fl::ParseStatus::kFrame);
  EXPECT_EQ(f.counter, 2u);
  EXPECT_EQ(reader.next(f).status, fl::ParseStatus::kNeedMore);
  const std::vector<std::uint8_t> garbage = {0xff, 0xff, 0xff, 0xff, 1, 2, 3};
  reader.feed(garbage);
  EXPECT_EQ(reader.next(f).status, fl::ParseStatus::kMalformed);
  reader.feed(good);
  EXPECT_EQ(reader.next(f).status, fl::ParseStatus::kMalformed);
  EXPECT_EQ(reader.buffered(), 0u);
}

TEST(LinkState, RefusesOtherLinksStaleAndReplayedCountersAndReflectedTypes) {
  fl::LinkState server_side(42, /*peer_is_server=*/false);
  EXPECT_EQ(server_side.accept(command(42, 1, "")), "");
  EXPECT_EQ(server_side.accept(command(42, 5, "")), "");  // gaps are fine
  EXPECT_NE(server_side.accept(command(42, 5, "")).find("stale or replayed counter 5"),
            std::string::npos);
  EXPECT_NE(server_side.accept(command(42, 2, "")).find("last accepted 5"), std::string::npos);
  EXPECT_NE(server_side.accept(command(41, 6, "")).find("frame for link 41 on link 42"),
            std::string::npos);
  fl::Frame reflected = command(42, 9, "");
  reflected.type = fl::FrameType::kReply;
  EXPECT_NE(server_side.accept(reflected).find("cannot come from the console"), std::string::npos);
  fl::Frame unknown = command(42, 10, "");
  unknown.type = static_cast<fl::FrameType>(0x7f);
  EXPECT_NE(server_side.accept(unknown).find("unknown frame type 127"), std::string::npos);
  EXPECT_EQ(server_side.last_counter(), 5u);  // nothing refused moved the counter
  fl::LinkState console_side(42, /*peer_is_server=*/true);
  EXPECT_NE(console_side.accept(command(42, 1, "")).find("cannot come from the server"),
            std::string::npos);
}

TEST(Key, LoadsAProtectedFileOfHexDigits) {
  const std::string text = "000102030405060708090A0B0C0D0E0F101112131415161718191a1b1c1d1e1f\n";
  const fl::Key k = fl::load_key(write_file("good.key", text, 0600));
  EXPECT_EQ(k, counting_key());
  EXPECT_EQ(fl::load_key(write_file("ro.key", text, 0400)), counting_key());
  EXPECT_EQ(fl::key_file_text(k), fl::to_hex(k) + "\n");
}

TEST(Key, RefusesLooseModesWrongContentAndNonFiles) {
  const std::string text = fl::key_file_text(counting_key());
  const auto message = [](const std::string& path) {
    try {
      fl::load_key(path);
    } catch (const fl::KeyError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  for (mode_t mode : {0644, 0640, 0604, 0660, 0606, 0610, 0601}) {
    const std::string path = write_file("loose.key", text, mode);
    const std::string m = message(path);
    EXPECT_NE(m.find(path + ": key file permissions"), std::string::npos) << m;
    EXPECT_NE(m.find("too open"), std::string::npos) << m;
  }
  EXPECT_NE(message(write_file("short.key", text.substr(0, 63), 0600)).find("holds 63 characters"),
            std::string::npos);
  EXPECT_NE(message(write_file("long.key", text + text, 0600)).find("64 hex digits"),
            std::string::npos);
  std::string bad = text;
  bad[10] = 'g';
  EXPECT_NE(message(write_file("bad.key", bad, 0600)).find("character 11 is not one"),
            std::string::npos);
  EXPECT_NE(message(write_file("empty.key", "", 0600)).find("holds 0 characters"),
            std::string::npos);
  EXPECT_NE(message((temp_dir() / "missing.key").string()).find("cannot open key file"),
            std::string::npos);
  const std::string dir = (temp_dir() / "dir.key").string();
  std::filesystem::create_directories(dir);
  ::chmod(dir.c_str(), 0700);
  EXPECT_NE(message(dir).find("not a regular file"), std::string::npos);
}

TEST(Key, WritesANewProtectedKeyAndNeverOverwrites) {
  const std::string path = (temp_dir() / "new.key").string();
  std::filesystem::remove(path);
  const fl::Key k = fl::write_new_key(path);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(fl::load_key(path), k);
  EXPECT_THROW(fl::write_new_key(path), fl::KeyError);
  EXPECT_EQ(fl::load_key(path), k);
}

TEST(Payload, ParsesObjectsAndRefusesTheRest) {
  // Why a payload was refused ("" when it was not).
  const auto refusal = [](std::string_view text) {
    const fms::Result<nlohmann::json> j = fl::parse_payload(text);
    return j ? std::string() : j.error().text();
  };
  auto j = fl::parse_payload(R"({"op":"load","text":"a\"[[[["})");
  ASSERT_TRUE(j);
  EXPECT_EQ((*j)["op"], "load");
  EXPECT_EQ(refusal("[1,2]"), "payload is not a JSON object");
  EXPECT_EQ(refusal("{\"op\":"), "payload is not JSON");
  EXPECT_EQ(refusal(""), "payload is not JSON");
  EXPECT_EQ(refusal(std::string(100000, '[')), "payload nested deeper than 32 levels");
  std::string deep = "{\"a\":";
  for (int i = 0; i < 30; ++i) deep += "[";
  for (int i = 0; i < 30; ++i) deep += "]";
  EXPECT_EQ(refusal(deep + "}"), "");
  // Invalid UTF-8 in a string is repaired on the way out, never thrown.
  nlohmann::json bad = {{"s", std::string("\xff\xfe")}};
  EXPECT_NO_THROW((void)fl::dump_payload(bad));
}
