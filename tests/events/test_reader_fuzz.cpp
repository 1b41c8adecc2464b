// Mutated event files (bit flips, truncations, inserted and overwritten bytes) must either read
// as a self-consistent stream or fail with InputError: never crash, hang or throw anything else.

#include "host/events/ecd_reader.hpp"
#include "host/events/replica_npy.hpp"
#include "host/events/tumvie_h5.hpp"
#include "host/io/input_error.hpp"
#include "tests/events/event_fixtures.hpp"
#include "tests/temp_dir.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

namespace e2egs::testing {
namespace {

const host::SensorSize kSensor{240, 180};

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// One random mutation of `bytes`, described in `what` for the failure message.
std::string mutate(std::string bytes, std::mt19937& rng, std::string& what) {
  auto pick = [&](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>(rng() % n); };
  switch (rng() % 5) {
    case 0:
    case 1: {  // bit flips, the most common
      const int flips = 1 + static_cast<int>(rng() % 8);
      what = fmt::format("{} bit flips:", flips);
      for (int i = 0; i < flips && !bytes.empty(); ++i) {
        const size_t at = pick(bytes.size());
        bytes[at] = static_cast<char>(bytes[at] ^ (1 << (rng() % 8)));
        what += fmt::format(" {}", at);
      }
      break;
    }
    case 2: {
      const size_t at = pick(bytes.size());
      what = fmt::format("truncated to {} of {} bytes", at, bytes.size());
      bytes.resize(at);
      break;
    }
    case 3: {
      const size_t at = pick(bytes.size() + 1), n = 1 + pick(16);
      what = fmt::format("{} bytes inserted at {}", n, at);
      std::string insert(n, '\0');
      for (char& c : insert) c = static_cast<char>(rng());
      bytes.insert(at, insert);
      break;
    }
    default: {
      const size_t at = pick(bytes.size()), n = 1 + pick(64);
      what = fmt::format("{} bytes overwritten at {}", n, at);
      for (size_t i = at; i < std::min(bytes.size(), at + n); ++i) bytes[i] = static_cast<char>(rng() % 4 ? rng() : 0);
      break;
    }
  }
  return bytes;
}

void expect_consistent(const host::EventStream& s, const std::string& what) {
  ASSERT_TRUE(s.x.size() == s.size() && s.y.size() == s.size() && s.p.size() == s.size()) << what;
  for (size_t i = 0; i < s.size(); ++i) {
    ASSERT_TRUE(std::isfinite(s.t[i]) && (i == 0 || s.t[i] >= s.t[i - 1])) << what << ": t at " << i;
    ASSERT_TRUE(s.x[i] < kSensor.width && s.y[i] < kSensor.height) << what << ": coordinates at " << i;
    ASSERT_TRUE(s.p[i] == 1 || s.p[i] == -1) << what << ": polarity at " << i;
  }
}

// Mutates `original` `rounds` times, runs `read` on each mutant, and counts the outcomes.
void fuzz(const std::filesystem::path& path, const std::string& original, int rounds, uint32_t seed,
          const std::function<void(const std::filesystem::path&, const std::string&)>& read) {
  std::mt19937 rng(seed);
  int accepted = 0, rejected = 0;
  for (int round = 0; round < rounds; ++round) {
    std::string what;
    const std::string bytes = mutate(original, rng, what);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    what = fmt::format("round {} ({})", round, what);
    try {
      read(path, what);
      ++accepted;
    } catch (const host::InputError& e) {
      ++rejected;
      ASSERT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos) << what << ": " << e.what();
    } catch (const std::exception& e) {
      FAIL() << what << ": threw a non-InputError: " << e.what();
    }
    if (::testing::Test::HasFatalFailure()) return;
  }
  // Both outcomes occur, or the mutations are not reaching the parser.
  EXPECT_GT(accepted, 0);
  EXPECT_GT(rejected, rounds / 10);
  ::testing::Test::RecordProperty("accepted", accepted);
}

TEST(ReaderFuzz, EcdText) {
  TempDir dir;
  const auto events = random_events(150, 31);
  std::string text = "# t x y p\n";
  for (size_t i = 0; i < events.size(); ++i)
    text += fmt::format("{:.6f} {} {} {}\n", events.t[i], events.x[i], events.y[i], events.p[i] > 0 ? 1 : 0);
  fuzz(dir / "events.txt", text, 1500, 1, [](const std::filesystem::path& p, const std::string& what) {
    expect_consistent(host::read_ecd_events(p, kSensor), what);
  });
}

TEST(ReaderFuzz, ReplicaNpy) {
  TempDir dir;
  const auto events = random_events(100, 32);
  for (auto dtype : {host::NpyDtype::Float64, host::NpyDtype::Float32}) {
    host::write_replica_events(dir / "base.npy", events, {.dtype = dtype});
    fuzz(dir / "gray_events_data.npy", file_bytes(dir / "base.npy"), 750, 2 + static_cast<uint32_t>(dtype),
         [](const std::filesystem::path& p, const std::string& what) {
           expect_consistent(host::read_replica_events(p, {.sensor = kSensor}), what);
         });
  }
}

TEST(ReaderFuzz, TumVieH5) {
  TempDir dir;
  const auto events = random_events(400, 33);
  std::mt19937 windows(34);
  for (bool compress : {true, false}) {
    host::write_tumvie_events(dir / "base.h5", events, {.compress = compress, .chunk_events = 64});
    fuzz(dir / "events.h5", file_bytes(dir / "base.h5"), 750, 5 + compress,
         [&](const std::filesystem::path& p, const std::string& what) {
           const host::TumVieEventFile file(p, kSensor);
           const auto all = file.read_all();
           expect_consistent(all, what);
           // A slice must be the matching part of the whole.
           const double t0 = all.empty() ? 0 : all.t[windows() % all.size()];
           const double t1 = t0 + 1e-4 * (windows() % 200);
           const auto [first, last] = all.index_range(t0, t1);
           const auto slice = file.read_slice(t0, t1);
           ASSERT_EQ(slice.size(), last - first) << what;
           if (!slice.empty()) {
             ASSERT_EQ(slice.t.front(), all.t[first]) << what;
           }
         });
  }
}

}  // namespace
}  // namespace e2egs::testing
