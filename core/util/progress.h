#pragma once
// Progress on long runs: on a terminal a redrawn bar with rate and ETA
// (at most 10 redraws a second); otherwise one plain line every ~10 s, so
// logs stay readable. Thread-safe; quiet mode prints nothing.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace bs {

class Progress {
 public:
  Progress(std::string label, uint64_t total, bool quiet = false);
  ~Progress();
  void add(uint64_t n);
  void finish();
  double elapsed_seconds() const;

 private:
  void draw(bool final);
  std::string label_;
  uint64_t total_;
  bool quiet_, tty_, done_ = false;
  std::atomic<uint64_t> count_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mu_;
};

// Seconds since an arbitrary epoch (monotonic), for wall-time records.
double now_seconds();
// Wall-clock time as ISO 8601 UTC ("2026-12-13T21:15:00Z"), for provenance records.
std::string utc_now();

}  // namespace bs
