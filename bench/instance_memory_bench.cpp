// What Cyclone DDS (Debian's 0.10.2) keeps in a writer's process per instance key, with the
// pipeline's QoS (RELIABLE, TRANSIENT_LOCAL or VOLATILE) and a reader in another process that
// takes everything: each "job" writes 10 HypothesisBatch instances and unregisters those of the
// job before. Prints the writer's RSS every 2,000 jobs (MB).
//
//   build/bin/instance_memory_bench [--jobs 6000] [--domain 205]
//
// Modes: "keep-last 1, new keys" (the pipeline's first writers), "keep-all, new keys" (keys
// made of job ids), "keep-all, 1,000 keys reused" (slots drawn again from a bounded pool, what
// the pipeline's KeySlots do). Not a test.
#include <dds/dds.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

#include "mapalign.h"

namespace {

double RssMb() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return 0;
}

struct Mode {
  const char* name;
  bool transient_local;
  bool keep_all;
  int pool;  // 0: a new key per job
};

dds_qos_t* QosFor(const Mode& m, bool reader) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(q,
                      m.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (reader || m.keep_all) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  }
  return q;
}

// The reader: takes everything until killed.
[[noreturn]] void Read(int domain, const Mode& m) {
  const dds_entity_t p =
      dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  dds_qos_t* q = QosFor(m, true);
  const dds_entity_t t =
      dds_create_topic(p, &mapalign_wire_HypothesisBatch_desc, "bench/instances", q, nullptr);
  const dds_entity_t r = dds_create_reader(p, t, q, nullptr);
  for (;;) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    const int n = dds_take(r, samples, infos, 16, 16);
    if (n > 0) {
      dds_return_loan(r, samples, n);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
}

void Write(int domain, const Mode& m, int jobs) {
  const dds_entity_t p =
      dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  dds_qos_t* q = QosFor(m, false);
  const dds_entity_t t =
      dds_create_topic(p, &mapalign_wire_HypothesisBatch_desc, "bench/instances", q, nullptr);
  const dds_entity_t w = dds_create_writer(p, t, q, nullptr);
  dds_delete_qos(q);
  dds_publication_matched_status_t st{};
  while (st.current_count < 1) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    dds_get_publication_matched_status(w, &st);
  }
  mapalign_wire_HypothesisBatch b;
  std::memset(&b, 0, sizeof b);
  char empty[] = "", scorer[] = "scorer", src[] = "src", dst[] = "dst";
  b.scorer_id = scorer;
  b.src_map_id = src;
  b.dst_map_id = dst;
  b.error = empty;
  b.options = empty;
  double matrices[60] = {0};
  b.matrices._buffer = matrices;
  b.matrices._length = b.matrices._maximum = 60;
  // The instance key is the batch's slot: ten per job, new ones every job or drawn again
  // from a pool of m.pool jobs' worth.
  auto slot = [&](int job, uint32_t k) {
    return static_cast<uint32_t>(m.pool ? job % m.pool : job) * 10 + k;
  };
  std::string id = "client:" + std::to_string(getpid());
  b.job_id = id.data();
  std::printf("%-28s", m.name);
  for (int j = 0; j < jobs; ++j) {
    for (uint32_t k = 0; k < 10; ++k) {
      b.round = 1;
      b.batch_index = k;
      b.slot = slot(j, k);
      dds_write(w, &b);
    }
    if (j > 0) {
      for (uint32_t k = 0; k < 10; ++k) {
        b.slot = slot(j - 1, k);
        dds_unregister_instance(w, &b);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(4));  // ~200 jobs/s
    if ((j + 1) % 2000 == 0) std::printf(" %8.1f", RssMb());
  }
  std::printf("\n");
  std::fflush(stdout);
  dds_delete(p);
}

}  // namespace

int main(int argc, char** argv) {
  int jobs = 6000, domain = 205;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--jobs") == 0) jobs = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--domain") == 0) domain = std::atoi(argv[i + 1]);
  }
  if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", "file://" MAPALIGN_SOURCE_DIR "/configs/cyclonedds/loopback.xml", 1);
  }
  const Mode modes[] = {{"keep-last 1, new keys", true, false, 0},
                        {"keep-all, new keys", true, true, 0},
                        {"keep-all, 1,000 keys reused", true, true, 1000}};
  std::printf(
      "writer RSS (MB) at every 2,000 jobs of 10 instances each, reader in another "
      "process\n");
  std::fflush(stdout);  // not copied into the children's buffers
  for (const Mode& m : modes) {
    // Each mode in fresh processes: what one leaves behind is not counted in the next.
    const pid_t reader = fork();
    if (reader == 0) Read(domain, m);
    const pid_t writer = fork();
    if (writer == 0) {
      Write(domain, m, jobs);
      _exit(0);
    }
    waitpid(writer, nullptr, 0);
    kill(reader, SIGKILL);
    waitpid(reader, nullptr, 0);
  }
  return 0;
}
