#include "cache.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <beamshaft/version.h>
#include <algorithm>
#include <cerrno>
#include <filesystem>

#include "core/util/error.h"
#include "hash.h"
#include "methods.h"

namespace bs::cmp {

namespace fs = std::filesystem;
using nlohmann::json;

Cache::Cache(std::string dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!fs::is_directory(dir_)) throw InputError(fmt::format("cache folder '{}' cannot be created", dir_));
}

std::string Cache::path(const std::string& key) const { return (fs::path(dir_) / (key + ".exr")).string(); }

std::pair<int, int> expected_raster(const Job& job) {
  if (job.kind == OutputKind::Image) {
    const json& c = job.scene.at("camera");
    return {c.at("width").get<int>(), c.at("height").get<int>()};
  }
  const json& g = job.scene.at("psi");
  return {g.at("nr").get<int>(), g.at("nz").get<int>()};
}

namespace {

// Checksum of every channel's name and float bits and of every metadata
// entry (the run's times, sample count, job record): catches bit rot inside
// the compressed pixel data, which still decodes to (wrong) finite values,
// and an edited time or count. Channels in name order: EXR stores them
// sorted, so a read may reorder them; std::map orders the metadata.
std::string content_hash(const Image& img) {
  std::vector<size_t> order(img.channels.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return img.channels[a] < img.channels[b]; });
  std::string bytes;
  for (size_t c : order) {
    bytes += img.channels[c];
    bytes.push_back('\0');
    const auto& plane = img.data[c];
    bytes.append(reinterpret_cast<const char*>(plane.data()), plane.size() * sizeof(float));
  }
  for (const auto& [k, v] : img.meta) {
    // An empty value is not stored by the EXR writer (core/util/image_exr.cpp drops empty
    // string attributes), so it cannot count.
    if (k == "content_hash" || v.empty()) continue;
    bytes += k;
    bytes.push_back('\0');
    bytes += v;
    bytes.push_back('\0');
  }
  return hash_hex(bytes);
}

// The job record stored with a result (what it was computed for), without
// what may differ between users of one cache (the checkout folder, which
// sweeps use it). Its content is checked by its key, which run-job
// recomputes before it stores or reads anything (executor.cpp).
std::string job_record(const Job& job) {
  json record = job_to_json(job);
  record.erase("configs");
  record.erase("base_dir");
  return record.dump();
}

double meta_number(const Image& img, const std::string& k) {
  const auto it = img.meta.find(k);
  return it == img.meta.end() ? 0.0 : std::stod(it->second);
}

}  // namespace

std::optional<CachedResult> Cache::load(const Job& job) const {
  const std::string p = path(job.key);
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  std::string problem;
  try {
    CachedResult r;
    r.out = read_exr(p);
    const auto [w, h] = expected_raster(job);
    const auto k = r.out.meta.find("cache_key");
    if (k == r.out.meta.end() || k->second != job.key) problem = "its key does not match its name";
    else if (r.out.width != w || r.out.height != h) problem = fmt::format("size {}x{}, expected {}x{}", r.out.width, r.out.height, w, h);
    else if (r.out.channel_index(value_channel(job.kind)) < 0) problem = "no channel " + value_channel(job.kind);
    else if (r.out.meta.count("content_hash") == 0 || r.out.meta.at("content_hash") != content_hash(r.out))
      problem = "its pixel data or metadata do not match their checksum";
    if (problem.empty()) {
      r.run_seconds = meta_number(r.out, "wall_time_s");
      r.preprocess_seconds = meta_number(r.out, "preprocess_s");
      r.samples_done = static_cast<uint64_t>(meta_number(r.out, "samples_done"));
      r.timing_repeats = std::max(1, static_cast<int>(meta_number(r.out, "timing_repeats")));
      const auto t = r.out.meta.find("timing");
      r.timing = t == r.out.meta.end() ? "single run" : t->second;
      return r;
    }
  } catch (const std::exception& e) {
    problem = e.what();
  }
  fmt::print(stderr, "compare: warning: cache file {} is unusable ({}); it is set aside and recomputed\n", p, problem);
  fs::rename(p, p + ".bad", ec);
  return std::nullopt;
}

void Cache::store(const Job& job, const RunResult& r) const {
  Image img = r.out;
  img.meta["cache_key"] = job.key;
  img.meta["job"] = job_record(job);
  img.meta["wall_time_s"] = fmt::format("{:.17g}", r.run_seconds);
  img.meta["preprocess_s"] = fmt::format("{:.17g}", r.preprocess_seconds);
  img.meta["samples_done"] = std::to_string(r.samples_done);
  img.meta["compare_code_version"] = kCodeVersion;
  img.meta["content_hash"] = content_hash(img);
  write_exr(path(job.key), img);
}

Cache::Lock::Lock(const Cache& c, const std::string& key) {
  const std::string p = (fs::path(c.dir()) / (key + ".lock")).string();
  fd_ = ::open(p.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot create lock file '{}'", p));
  while (::flock(fd_, LOCK_EX) != 0)
    if (errno != EINTR) throw std::runtime_error(fmt::format("cannot lock '{}'", p));
}

Cache::Lock::~Lock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the flock
}

}  // namespace bs::cmp
