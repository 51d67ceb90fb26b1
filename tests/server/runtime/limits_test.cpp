// The memory budget behind max_request_bytes (cgroup limits) and the client identity behind the
// per-client spool quota.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "client_identity.h"
#include "memory_budget.h"

namespace anacal::server {
namespace {

namespace fs = std::filesystem;

// A fake /proc/self/cgroup and /sys/fs/cgroup tree.
class FakeCgroup : public ::testing::Test {
 protected:
  void SetUp() override {
    base = fs::temp_directory_path() / ("anacal_cgroup_" + std::to_string(::getpid()));
    fs::remove_all(base);
    fs::create_directories(base / "sys");
    files.self_cgroup = base / "self_cgroup";
    files.mount = base / "sys";
  }
  void TearDown() override { fs::remove_all(base); }
  void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  fs::path base;
  CgroupFiles files;
};

constexpr std::int64_t kGiB = 1LL << 30;

// Protects: in a memory-limited cgroup v2 (containers, systemd MemoryMax=) the per-request
// default came from physical RAM, so admitted requests could add up to far more than the
// cgroup allows and the OOM killer ended the daemon. The lowest limit along the path counts.
TEST_F(FakeCgroup, V2LimitOfTheCgroupOrAnAncestorIsUsedWhenLower) {
  write(files.self_cgroup, "0::/system.slice/anacald.service\n");
  write(files.mount / "system.slice/anacald.service/memory.max", "max\n");
  write(files.mount / "system.slice/memory.max", std::to_string(2 * kGiB) + "\n");
  const auto limit = cgroup_memory_limit(files);
  ASSERT_TRUE(limit);
  EXPECT_EQ(limit->bytes, 2 * kGiB);
  EXPECT_EQ(limit->source, (files.mount / "system.slice/memory.max").string());
  const MemoryBudget b = memory_budget(16 * kGiB, files);
  EXPECT_EQ(b.bytes, 2 * kGiB);
  EXPECT_NE(b.source.find("cgroup"), std::string::npos) << b.source;
  // A cgroup limit above physical memory changes nothing.
  EXPECT_EQ(memory_budget(kGiB, files).bytes, kGiB);
  EXPECT_EQ(memory_budget(kGiB, files).source, "physical memory");
  // The own cgroup's limit when it is the lowest.
  write(files.mount / "system.slice/anacald.service/memory.max", std::to_string(kGiB / 2) + "\n");
  EXPECT_EQ(memory_budget(16 * kGiB, files).bytes, kGiB / 2);
}

TEST_F(FakeCgroup, V1MemoryControllerAndItsNoLimitValue) {
  write(files.self_cgroup, "5:cpu,cpuacct:/x\n4:memory:/docker/abc\n0::/\n");
  write(files.mount / "memory/docker/abc/memory.limit_in_bytes", "9223372036854771712\n");  // no limit
  EXPECT_FALSE(cgroup_memory_limit(files));
  EXPECT_EQ(memory_budget(8 * kGiB, files).bytes, 8 * kGiB);
  // Inside a container the own path is often not mounted; the mount's own file is the limit.
  write(files.mount / "memory/memory.limit_in_bytes", std::to_string(3 * kGiB) + "\n");
  EXPECT_EQ(memory_budget(8 * kGiB, files).bytes, 3 * kGiB);
}

TEST_F(FakeCgroup, NothingReadableMeansPhysicalMemory) {
  EXPECT_FALSE(cgroup_memory_limit(files));  // no self_cgroup file
  write(files.self_cgroup, "0::/a\n");
  write(files.mount / "a/memory.max", "garbage\n");
  EXPECT_FALSE(cgroup_memory_limit(files));
  EXPECT_EQ(memory_budget(5 * kGiB, files).bytes, 5 * kGiB);
  EXPECT_EQ(memory_budget(0, files).bytes, 0);
  EXPECT_GT(physical_memory_bytes(), 0);
}

// Protects: the per-client spool quota counts a host's connections together, whatever the port.
TEST(ClientIdentity, PeerWithoutThePort) {
  EXPECT_EQ(peer_host("ipv4:127.0.0.1:50123"), "ipv4:127.0.0.1");
  EXPECT_EQ(peer_host("ipv4:10.1.2.3:1"), "ipv4:10.1.2.3");
  EXPECT_EQ(peer_host("ipv6:[::1]:50123"), "ipv6:[::1]");
  EXPECT_EQ(peer_host("ipv6:%5B::1%5D:50123"), "ipv6:%5B::1%5D");  // gRPC's URI form
  EXPECT_EQ(peer_host("ipv6:::1"), "ipv6:::1");  // no bracketed address: kept whole
  EXPECT_EQ(peer_host("unix:/run/anacald.sock"), "unix:/run/anacald.sock");
  EXPECT_EQ(peer_host(""), "unknown");
}

}  // namespace
}  // namespace anacal::server
