// A real full disk: the server's data directory on a small tmpfs, filled up by a ballast file
// while a device streams. Needs root (mount(2)); skipped with a message otherwise. Unlike
// Durability.AFullDatabase... (the --max-db-mib cap), here SQLite itself gets ENOSPC.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

#include "pdr/sim/foot_walk.h"
#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

constexpr std::size_t kBatch = 10;
constexpr const char* kTmpfsSize = "size=6m";

// A tmpfs mounted on a fresh folder for the test's life (the server must be gone first).
class SmallTmpfs {
 public:
  SmallTmpfs() : mount_point_(base_.path() / "disk") {
    std::filesystem::create_directory(mount_point_);
    if (::geteuid() != 0) {
      why_not_ = "not root: mounting a tmpfs needs it (CI runs as root)";
    } else if (::mount("tmpfs", mount_point_.c_str(), "tmpfs", 0, kTmpfsSize) != 0) {
      why_not_ = std::string("mount tmpfs failed: ") + std::strerror(errno);
    } else {
      mounted_ = true;
    }
  }
  ~SmallTmpfs() {
    if (mounted_) ::umount2(mount_point_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& why_not() const { return why_not_; }
  std::filesystem::path data_dir() const { return mount_point_ / "data"; }
  std::filesystem::path ballast() const { return mount_point_ / "ballast"; }

 private:
  TempDir base_;
  std::filesystem::path mount_point_;
  bool mounted_ = false;
  std::string why_not_;
};

// Writes the ballast until the file system refuses (ENOSPC); returns the bytes it took.
std::size_t fill(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return 0;
  std::setvbuf(file, nullptr, _IONBF, 0);  // each fwrite reaches the file system: the count is exact
  const std::string block(4096, 'x');
  std::size_t written = 0;
  while (std::fwrite(block.data(), 1, block.size(), file) == block.size()) written += block.size();
  std::fclose(file);
  return written;
}

TEST(FullDisk, ARealFullFileSystemRefusesWithoutAckKeepsReadsAndResumesWhenSpaceReturns) {
  SmallTmpfs disk;
  if (!disk.mounted()) GTEST_SKIP() << "FullDisk skipped: " << disk.why_not();
  std::filesystem::create_directory(disk.data_dir());
  ServerProcess server(ExistingDataDir{disk.data_dir()});
  ASSERT_TRUE(server.started()) << server.transcript();
  sim::FootWalkSettings settings;
  settings.leg_m = 150.0;  // about 4 minutes at 100 Hz: more than the space left below
  const std::vector<ImuSample> samples = sim::simulate_foot_walk(settings).samples;
  const auto frames = static_cast<std::uint32_t>((samples.size() + kBatch - 1) / kBatch);

  // GIVEN a session that has stored its first frames, then a disk with no space left
  TestDevice device(server.port());
  const auto welcome = device.open(make_hello("disk-device", 10.0));
  ASSERT_TRUE(welcome);
  device.send_frames(std::span(samples).first(50 * kBatch), kBatch, 1, proto::Encoding::binary);
  ASSERT_TRUE(device.wait_for_ack(50)) << device.describe();
  const std::size_t ballast_bytes = fill(disk.ballast());
  ASSERT_GT(ballast_bytes, 0u);

  // WHEN the device streams on
  device.send_frames(samples, kBatch, 51, proto::Encoding::binary);
  const auto error = device.wait_for_error();

  // THEN the frames that could not be stored are refused, not acknowledged
  ASSERT_TRUE(error) << "acked " << device.acked_seq() << " of " << frames << " with the disk full";
  EXPECT_EQ(error->code, "storage_unavailable") << error->message;
  EXPECT_EQ(device.close_code(), 1013);
  EXPECT_LT(device.acked_seq(), frames);
  const std::uint32_t acked_when_full = device.acked_seq();
  HttpClient anonymous(server.port());
  const HttpResponse ready = anonymous.get("/readyz");
  EXPECT_EQ(ready.status, 503u) << ready.body;
  EXPECT_EQ(ready.json()["database"], "disk_full") << ready.body;
  // ... reads keep working, with every acknowledged sample
  HttpClient reader(server.port(), ServerProcess::kToken);
  EXPECT_EQ(reader.get("/v1/sessions/" + welcome->session_id).status, 200u);
  EXPECT_GE(stored_samples(reader, welcome->session_id).size(), std::size_t{acked_when_full} * kBatch);
  EXPECT_EQ(reader.get("/v1/sessions").status, 200u);

  // WHEN space returns, with no restart: the server finds out by itself (its write probe)
  std::filesystem::remove(disk.ballast());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  unsigned ready_status = 0;
  while (std::chrono::steady_clock::now() < deadline && (ready_status = anonymous.get("/readyz").status) != 200) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(ready_status, 200u) << "still refusing writes 30 s after space returned";

  // THEN the device resumes where the server says and the whole walk is stored, each sample once
  proto::Hello hello = make_hello("disk-device", 10.0);
  hello.session_id = welcome->session_id;
  TestDevice resumed(server.port());
  const auto again = resumed.open(hello);
  ASSERT_TRUE(again) << resumed.describe();
  EXPECT_TRUE(again->resumed);
  EXPECT_GE(again->resume_seq, acked_when_full);
  resumed.send_frames(samples, kBatch, again->resume_seq + 1, proto::Encoding::binary);
  ASSERT_TRUE(resumed.wait_for_ack(frames)) << resumed.describe();
  ASSERT_TRUE(resumed.end_session());
  const std::vector<ImuSample> stored = stored_samples(reader, welcome->session_id);
  ASSERT_EQ(stored.size(), samples.size());
  for (std::size_t i = 0; i < stored.size(); ++i) ASSERT_EQ(stored[i].t_us, samples[i].t_us) << i;
  std::cout << "full disk: tmpfs " << kTmpfsSize << ", ballast " << ballast_bytes << " B, acked " << acked_when_full
            << " of " << frames << " frames when full, refused with " << error->code << ", resumed at "
            << again->resume_seq << ", " << stored.size() << " samples stored once" << std::endl;
  server.terminate();
  server.join_output();
  // ... and the operator's log says why ingest stopped (not only a counter)
  const std::string log = server.stderr_text();
  EXPECT_NE(log.find(" error storage_failed code=disk_full "), std::string::npos) << log;
}

}  // namespace
}  // namespace pdr::test
