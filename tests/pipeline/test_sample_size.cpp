// Cyclone's Internal/MaxSampleSize (set in configs/cyclonedds/*.xml, issue 11): a reader whose
// configuration has it drops a larger sample from another process as it arrives, before it is
// reassembled and deserialized, and still takes the small samples after it.
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "mapalign/wire/convert.h"

namespace {

constexpr const char* kLoopback = "file://" MAPALIGN_SOURCE_DIR "/configs/cyclonedds/loopback.xml";
constexpr const char* kTopic = "mapalign_test/sample_size";

int Domain() {
  const char* offset = std::getenv("MAPALIGN_TEST_DOMAIN_OFFSET");
  return 80 + (offset && *offset ? std::atoi(offset) : 0);
}

dds_qos_t* Reliable() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  return q;
}

// The writer process: the shipped configuration (256 MiB), a 2 MB map then a 1 kB one.
[[noreturn]] void WriteBigThenSmall(int domain) {
  setenv("CYCLONEDDS_URI", kLoopback, 1);
  const dds_entity_t p = dds_create_participant(domain, nullptr, nullptr);
  const dds_entity_t t =
      dds_create_topic(p, &mapalign_wire_MapSample_desc, kTopic, nullptr, nullptr);
  dds_qos_t* q = Reliable();
  const dds_entity_t w = dds_create_writer(p, t, q, nullptr);
  dds_delete_qos(q);
  if (p < 0 || t < 0 || w < 0) _exit(2);
  dds_publication_matched_status_t m{};
  for (int i = 0; i < 1000 && m.current_count == 0; ++i) {
    dds_get_publication_matched_status(w, &m);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (m.current_count == 0) _exit(3);
  for (const auto& [id, side] : {std::pair<const char*, int>{"big", 1448}, {"small", 32}}) {
    std::vector<uint8_t> pixels(size_t(side) * side, 255);
    mapalign_wire_MapSample s{};
    s.map_id = const_cast<char*>(id);
    s.width = s.height = side;
    s.pixels._buffer = pixels.data();
    s.pixels._length = s.pixels._maximum = static_cast<uint32_t>(pixels.size());
    if (dds_write(w, &s) < 0) _exit(4);
  }
  dds_wait_for_acks(w, DDS_SECS(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  dds_delete(p);
  _exit(0);
}

TEST(SampleSize, TheShippedConfigsSetMaxSampleSize) {
  for (const char* name : {"loopback.xml", "lan.xml"}) {
    std::ifstream f(std::string(MAPALIGN_SOURCE_DIR "/configs/cyclonedds/") + name);
    std::stringstream text;
    text << f.rdbuf();
    EXPECT_NE(text.str().find("<MaxSampleSize>256MiB</MaxSampleSize>"), std::string::npos) << name;
  }
}

TEST(SampleSize, AReaderDropsSamplesAboveItsMaxSampleSize) {
  const int domain = Domain();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) WriteBigThenSmall(domain);  // before this process has any DDS entity

  // The shipped configuration, with the limit lowered to 1 MiB for this reader only.
  const std::string uri = std::string(kLoopback) +
                          ",<CycloneDDS><Domain Id=\"any\"><Internal><MaxSampleSize>1MiB"
                          "</MaxSampleSize></Internal></Domain></CycloneDDS>";
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  const dds_entity_t p = dds_create_participant(domain, nullptr, nullptr);
  ASSERT_GT(p, 0) << dds_strretcode(p);
  const dds_entity_t t =
      dds_create_topic(p, &mapalign_wire_MapSample_desc, kTopic, nullptr, nullptr);
  ASSERT_GT(t, 0);
  dds_qos_t* q = Reliable();
  const dds_entity_t r = dds_create_reader(p, t, q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(r, 0);

  std::vector<std::string> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (got.empty() && std::chrono::steady_clock::now() < deadline) {
    void* samples[4] = {};
    dds_sample_info_t infos[4];
    const int n = dds_take(r, samples, infos, 4, 4);
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data)
        got.push_back(static_cast<mapalign_wire_MapSample*>(samples[i])->map_id);
    }
    if (n > 0) dds_return_loan(r, samples, n);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  int status = 0;
  waitpid(child, &status, 0);
  // Anything still on its way after the small one.
  void* samples[4] = {};
  dds_sample_info_t infos[4];
  const int n = dds_take(r, samples, infos, 4, 4);
  for (int i = 0; i < n; ++i) {
    if (infos[i].valid_data)
      got.push_back(static_cast<mapalign_wire_MapSample*>(samples[i])->map_id);
  }
  if (n > 0) dds_return_loan(r, samples, n);
  dds_delete(p);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "writer status " << status;
  EXPECT_EQ(got, std::vector<std::string>{"small"});
}

}  // namespace
