#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <nlohmann/json.hpp>

#include "gtbuild/config/config_io.hpp"
#include "runlog.hpp"

namespace gtbuild {
namespace {
using json = nlohmann::ordered_json;

std::tm utc_tm() {
  const std::time_t s = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&s, &tm);
  return tm;
}
std::string iso_time() {
  const std::tm tm = utc_tm();
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}
std::string compact_time() {
  const std::tm tm = utc_tm();
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}
}  // namespace

struct RunLog::Impl {
  std::mutex m;
  std::FILE* f = nullptr;
};

RunLog::RunLog(const std::filesystem::path& dir, const std::string& what) : impl_(new Impl) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  path_ = dir / (compact_time() + "-" + std::to_string(::getpid()) + "-" + what + ".jsonl");
  impl_->f = std::fopen(path_.c_str(), "a");
  if (!impl_->f) throw std::runtime_error(path_.string() + ": cannot create the run log");
}

RunLog::~RunLog() {
  if (impl_->f) std::fclose(impl_->f);
  delete impl_;
}

void RunLog::line(const std::string& object) {
  std::lock_guard<std::mutex> lock(impl_->m);
  std::fputs(object.c_str(), impl_->f);
  std::fputc('\n', impl_->f);
  std::fflush(impl_->f);
}

void RunLog::start(const BuildOptions& o, const std::string& interrupted_holder) {
  json j{{"time", iso_time()}, {"event", "start"}, {"dataset", o.dataset.string()},
         {"out", o.out.string()}, {"pid", ::getpid()}};
  if (o.shard) j["shard"] = std::to_string(o.shard->index) + "/" + std::to_string(o.shard->count);
  j["force"] = o.force;
  if (!interrupted_holder.empty()) j["resumes_interrupted_run"] = interrupted_holder;
  j["config"] = json::parse(config_to_json(o.config, -1));
  line(j.dump(-1, ' ', false, json::error_handler_t::replace));  // paths need not be UTF-8
}

void RunLog::sequence(const std::string& id, const std::string& status, double seconds, const std::string& reason,
                      const std::vector<std::string>& warnings) {
  json j{{"time", iso_time()}, {"event", status}, {"sequence", id}, {"seconds", seconds}};
  if (!reason.empty()) j["reason"] = reason;
  if (!warnings.empty()) j["warnings"] = warnings;
  line(j.dump(-1, ' ', false, json::error_handler_t::replace));  // reasons may quote invalid UTF-8
}

void RunLog::end(const BuildResult& r) {
  json j{{"time", iso_time()},
         {"event", "end"},
         {"built", r.built},
         {"skipped", r.skipped},
         {"removed", r.removed},
         {"failed", r.failures.size()},
         {"exit_status", r.exit_code()},
         {"wall_seconds", r.wall_seconds}};
  if (!r.output_error.empty()) j["output_error"] = r.output_error;  // what stopped the run (exit status 3)
  line(j.dump(-1, ' ', false, json::error_handler_t::replace));
}

}  // namespace gtbuild
