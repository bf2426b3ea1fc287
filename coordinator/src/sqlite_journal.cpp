// The coordinator's journal in SQLite (Debian's libsqlite3): two tables, jobs in flight and
// results, in WAL mode with synchronous=NORMAL: every commit survives the process being
// killed (kill -9, the failure the journal is for); only a power loss may take the last
// commits. A result's columns are the ones looked up; the rest of it is one blob (Encode).
#include <sqlite3.h>

#include <cstring>
#include <vector>

#include "mapalign/journal.h"

namespace mapalign::coordinator {
namespace {

// The result's fields in a versioned binary form (exact doubles, no parsing).
class Writer {
 public:
  void U8(uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void U32(uint32_t v) { Raw(&v, sizeof v); }
  void U64(uint64_t v) { Raw(&v, sizeof v); }
  void F64(double v) { Raw(&v, sizeof v); }
  void Str(const std::string& s) {
    U32(static_cast<uint32_t>(s.size()));
    out_.append(s);
  }
  const std::string& out() const { return out_; }

 private:
  void Raw(const void* p, size_t n) { out_.append(static_cast<const char*>(p), n); }
  std::string out_;
};

class Reader {
 public:
  Reader(const void* data, size_t size) : p_(static_cast<const char*>(data)), left_(size) {}
  bool ok() const { return ok_; }
  uint8_t U8() {
    uint8_t v = 0;
    Raw(&v, 1);
    return v;
  }
  uint32_t U32() {
    uint32_t v = 0;
    Raw(&v, sizeof v);
    return v;
  }
  uint64_t U64() {
    uint64_t v = 0;
    Raw(&v, sizeof v);
    return v;
  }
  double F64() {
    double v = 0;
    Raw(&v, sizeof v);
    return v;
  }
  std::string Str() {
    const uint32_t n = U32();
    if (!ok_ || n > left_) {
      ok_ = false;
      return {};
    }
    std::string s(p_, n);
    p_ += n;
    left_ -= n;
    return s;
  }

 private:
  void Raw(void* v, size_t n) {
    if (!ok_ || n > left_) {
      ok_ = false;
      return;
    }
    std::memcpy(v, p_, n);
    p_ += n;
    left_ -= n;
  }
  const char* p_;
  size_t left_;
  bool ok_ = true;
};

// 1: up to the identity; 2: + has_estimate, confidence and its features; 3: + the conflicts;
// 4: + the reverse conflict; 5: + the destination's structure (appended: a field added to results
// is appended under a new version, and older rows still read).
constexpr uint8_t kBodyVersion = 5;

std::vector<double*> Features(ConfidenceFeatures& f) {
  return {&f.quality, &f.wall_forward, &f.wall_reverse, &f.inside,
          &f.score,   &f.runner_up,    &f.support,      &f.faces};
}

std::string Encode(const wire::Result& r) {
  Writer w;
  w.U8(kBodyVersion);
  for (const std::string* s :
       {&r.status, &r.error, &r.result.reason, &r.client, &r.src_map_id, &r.dst_map_id}) {
    w.Str(*s);
  }
  w.U32(static_cast<uint32_t>(r.error_kind));
  const AlignmentResult& a = r.result;
  w.U8(a.aligned ? 1 : 0);
  for (double v : a.transform.m) w.F64(v);
  w.F64(a.score);
  w.U32(a.hypothesis_id);
  w.U64(a.hypotheses_generated);
  w.U64(a.hypotheses_kept);
  w.U64(a.hypotheses_scored);
  w.U32(a.src_faces);
  w.U32(a.dst_faces);
  const StageTimes& t = a.times;
  for (double v : {t.interpret_src_ms, t.interpret_dst_ms, t.hypothesize_ms, t.score_ms,
                   t.select_ms, t.total_ms}) {
    w.F64(v);
  }
  w.U32(r.scorers_used);
  w.U64(r.src_version);
  w.U64(r.dst_version);
  w.U8(a.has_estimate ? 1 : 0);
  w.F64(a.confidence);
  ConfidenceFeatures features = a.features;
  for (double* v : Features(features)) w.F64(*v);
  w.F64(features.conflict);
  w.F64(features.rival_conflict);
  w.F64(features.reverse_conflict);
  w.F64(features.dst_structure);
  return w.out();
}

bool Decode(const std::string& job_id, const void* data, size_t size, wire::Result* out) {
  Reader rd(data, size);
  const uint8_t version = rd.U8();
  if (version < 1 || version > kBodyVersion) return false;
  wire::Result r;
  r.job_id = job_id;
  for (std::string* s :
       {&r.status, &r.error, &r.result.reason, &r.client, &r.src_map_id, &r.dst_map_id}) {
    *s = rd.Str();
  }
  const uint32_t kind = rd.U32();
  if (kind > static_cast<uint32_t>(Error::Kind::kInternal)) return false;
  r.error_kind = static_cast<Error::Kind>(kind);
  AlignmentResult& a = r.result;
  a.aligned = rd.U8() != 0;
  for (double& v : a.transform.m) v = rd.F64();
  a.score = rd.F64();
  a.hypothesis_id = rd.U32();
  a.hypotheses_generated = rd.U64();
  a.hypotheses_kept = rd.U64();
  a.hypotheses_scored = rd.U64();
  a.src_faces = rd.U32();
  a.dst_faces = rd.U32();
  StageTimes& t = a.times;
  for (double* v : {&t.interpret_src_ms, &t.interpret_dst_ms, &t.hypothesize_ms, &t.score_ms,
                    &t.select_ms, &t.total_ms}) {
    *v = rd.F64();
  }
  r.scorers_used = rd.U32();
  r.src_version = rd.U64();
  r.dst_version = rd.U64();
  if (version >= 2) {
    a.has_estimate = rd.U8() != 0;
    a.confidence = rd.F64();
    for (double* v : Features(a.features)) *v = rd.F64();
  }
  if (version >= 3) {
    a.features.conflict = rd.F64();
    a.features.rival_conflict = rd.F64();
  }
  if (version >= 4) a.features.reverse_conflict = rd.F64();
  if (version >= 5) a.features.dst_structure = rd.F64();
  if (!rd.ok()) return false;
  *out = std::move(r);
  return true;
}

int64_t Signed(uint64_t v) {
  int64_t s;
  std::memcpy(&s, &v, sizeof s);
  return s;
}
uint64_t Unsigned(int64_t v) {
  uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

class SqliteJournal : public Journal {
 public:
  SqliteJournal(const std::string& path, size_t results_kept)
      : path_(path), results_kept_(results_kept) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
        SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      db_ = nullptr;
      throw Error(Error::Kind::kInput, "journal " + path + ": cannot open: " + why);
    }
    sqlite3_busy_timeout(db_, 5000);
    try {
      Exec("PRAGMA journal_mode=WAL");
      Exec("PRAGMA synchronous=NORMAL");
      // A small page cache: the journal appends results and jobs and looks a job id up; the
      // pages it touches again are few and the file is in the system's page cache anyway. The
      // default (2 MB) filled with every page of the 1024 results kept, over as many jobs.
      Exec("PRAGMA cache_size=-256");
      Exec(
          "CREATE TABLE IF NOT EXISTS jobs(job_id TEXT PRIMARY KEY, client TEXT NOT NULL, "
          "src_map_id TEXT NOT NULL, src_version INTEGER NOT NULL, dst_map_id TEXT NOT NULL, "
          "dst_version INTEGER NOT NULL, config TEXT NOT NULL, timeout_ms INTEGER NOT NULL, "
          "start_ms REAL NOT NULL, deadline_ms REAL NOT NULL)");
      Exec(
          "CREATE TABLE IF NOT EXISTS results(seq INTEGER PRIMARY KEY AUTOINCREMENT, "
          "job_id TEXT NOT NULL UNIQUE, client TEXT NOT NULL, body BLOB NOT NULL)");
    } catch (...) {
      sqlite3_close(db_);
      throw;
    }
  }
  ~SqliteJournal() override {
    for (auto& [sql, stmt] : statements_) sqlite3_finalize(stmt);
    sqlite3_close(db_);
  }

  void AddJob(const JournaledJob& job) override {
    const wire::Request& r = job.request;
    sqlite3_stmt* s = Prepare(
        "INSERT OR IGNORE INTO jobs(job_id, client, src_map_id, src_version, dst_map_id, "
        "dst_version, config, timeout_ms, start_ms, deadline_ms) VALUES(?,?,?,?,?,?,?,?,?,?)");
    Text(s, 1, r.job_id);
    Text(s, 2, r.client);
    Text(s, 3, r.src_map_id);
    sqlite3_bind_int64(s, 4, Signed(r.src_version));
    Text(s, 5, r.dst_map_id);
    sqlite3_bind_int64(s, 6, Signed(r.dst_version));
    Text(s, 7, r.config);
    sqlite3_bind_int64(s, 8, r.timeout_ms);
    sqlite3_bind_double(s, 9, job.start_ms);
    sqlite3_bind_double(s, 10, job.deadline_ms);
    Done(s);
  }

  void AddResult(const wire::Result& result) override {
    // One transaction: the result is journaled and the job leaves the jobs in flight at once.
    Exec("BEGIN IMMEDIATE");
    try {
      sqlite3_stmt* s =
          Prepare("INSERT OR IGNORE INTO results(job_id, client, body) VALUES(?,?,?)");
      Text(s, 1, result.job_id);
      Text(s, 2, result.client);
      const std::string body = Encode(result);
      sqlite3_bind_blob(s, 3, body.data(), static_cast<int>(body.size()), SQLITE_TRANSIENT);
      Done(s);
      s = Prepare("DELETE FROM jobs WHERE job_id = ?");
      Text(s, 1, result.job_id);
      Done(s);
      s = Prepare("DELETE FROM results WHERE seq <= (SELECT MAX(seq) FROM results) - ?");
      sqlite3_bind_int64(s, 1, static_cast<int64_t>(results_kept_));
      Done(s);
      Exec("COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }

  std::optional<std::string> ClientOf(const std::string& job_id) override {
    for (const char* sql : {"SELECT client FROM jobs WHERE job_id = ?",
                            "SELECT client FROM results WHERE job_id = ?"}) {
      sqlite3_stmt* s = Prepare(sql);
      Text(s, 1, job_id);
      std::optional<std::string> client;
      if (Step(s)) client = ColumnText(s, 0);
      sqlite3_reset(s);
      if (client) return client;
    }
    return std::nullopt;
  }

  bool Finished(const std::string& job_id) override {
    sqlite3_stmt* s = Prepare("SELECT 1 FROM results WHERE job_id = ?");
    Text(s, 1, job_id);
    const bool found = Step(s);
    sqlite3_reset(s);
    return found;
  }

  std::vector<JournaledJob> InFlight() override {
    sqlite3_stmt* s = Prepare(
        "SELECT job_id, client, src_map_id, src_version, dst_map_id, dst_version, config, "
        "timeout_ms, start_ms, deadline_ms FROM jobs ORDER BY rowid");
    std::vector<JournaledJob> out;
    while (Step(s)) {
      JournaledJob j;
      wire::Request& r = j.request;
      r.job_id = ColumnText(s, 0);
      r.client = ColumnText(s, 1);
      r.src_map_id = ColumnText(s, 2);
      r.src_version = Unsigned(sqlite3_column_int64(s, 3));
      r.dst_map_id = ColumnText(s, 4);
      r.dst_version = Unsigned(sqlite3_column_int64(s, 5));
      r.config = ColumnText(s, 6);
      r.timeout_ms = static_cast<uint32_t>(sqlite3_column_int64(s, 7));
      j.start_ms = sqlite3_column_double(s, 8);
      j.deadline_ms = sqlite3_column_double(s, 9);
      out.push_back(std::move(j));
    }
    sqlite3_reset(s);
    return out;
  }

  std::vector<wire::Result> LatestResults(size_t count) override {
    sqlite3_stmt* s = Prepare(
        "SELECT job_id, body FROM (SELECT seq, job_id, body FROM results ORDER BY seq DESC "
        "LIMIT ?) ORDER BY seq");
    sqlite3_bind_int64(s, 1, static_cast<int64_t>(count));
    std::vector<wire::Result> out;
    while (Step(s)) {
      wire::Result r;
      // A row this version cannot read is left alone (it stays in the file).
      if (Decode(ColumnText(s, 0), sqlite3_column_blob(s, 1),
                 static_cast<size_t>(sqlite3_column_bytes(s, 1)), &r)) {
        out.push_back(std::move(r));
      }
    }
    sqlite3_reset(s);
    return out;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw Error(Error::Kind::kInternal,
                "journal " + path_ + ": " + what + ": " + sqlite3_errmsg(db_));
  }
  void Exec(const char* sql) {
    char* message = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string why = message ? message : "?";
      sqlite3_free(message);
      throw Error(Error::Kind::kInput, "journal " + path_ + ": " + sql + ": " + why);
    }
  }
  sqlite3_stmt* Prepare(const char* sql) {
    sqlite3_stmt*& s = statements_[sql];
    if (s == nullptr && sqlite3_prepare_v2(db_, sql, -1, &s, nullptr) != SQLITE_OK) {
      Fail(std::string("preparing ") + sql);
    }
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    return s;
  }
  static void Text(sqlite3_stmt* s, int index, const std::string& v) {
    sqlite3_bind_text(s, index, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  static std::string ColumnText(sqlite3_stmt* s, int column) {
    const unsigned char* t = sqlite3_column_text(s, column);
    return t ? std::string(reinterpret_cast<const char*>(t),
                           static_cast<size_t>(sqlite3_column_bytes(s, column)))
             : std::string();
  }
  // True while there is a row.
  bool Step(sqlite3_stmt* s) {
    const int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) return true;
    if (rc != SQLITE_DONE) Fail("reading");
    return false;
  }
  void Done(sqlite3_stmt* s) {
    if (sqlite3_step(s) != SQLITE_DONE) Fail("writing");
    sqlite3_reset(s);
  }

  std::string path_;
  size_t results_kept_;
  sqlite3* db_ = nullptr;
  std::map<std::string, sqlite3_stmt*> statements_;
};

}  // namespace

std::unique_ptr<Journal> OpenSqliteJournal(const std::string& path, size_t results_kept) {
  return std::make_unique<SqliteJournal>(path, results_kept);
}

}  // namespace mapalign::coordinator
