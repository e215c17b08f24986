#pragma once
// The result cache: one EXR per job, <dir>/<key>.exr, holding the method's
// output channels and, in its metadata, the key, the job and the run's wall
// times. Files are written through core's atomic_write (temporary + rename),
// so a file under a final name is complete; a load still checks the key, the
// value channel and the raster size, and a file that fails is moved aside
// (<key>.exr.bad) and recomputed, never taken as a result.
#include <optional>
#include <string>

#include "core/estimator.h"
#include "plan.h"

namespace bs::cmp {

struct CachedResult {
  Image out;
  double run_seconds = 0, preprocess_seconds = 0;
  uint64_t samples_done = 0;
  int timing_repeats = 1;   // run_seconds is the minimum of this many timed runs
  std::string timing;       // how it was timed, for the rows ("min of 5 after a warm-up", ...)
};

// Raster a job's output must have: camera width x height (image) or nr x nz (psi).
std::pair<int, int> expected_raster(const Job& job);

class Cache {
 public:
  explicit Cache(std::string dir);  // creates the folder; throws InputError if it cannot
  const std::string& dir() const { return dir_; }
  std::string path(const std::string& key) const;
  std::optional<CachedResult> load(const Job& job) const;
  bool has(const Job& job) const { return load(job).has_value(); }
  void store(const Job& job, const RunResult& r) const;

  // Exclusive lock of one key across processes (flock on <key>.lock): two
  // sweeps sharing the cache compute a job once. The kernel drops it when the
  // holder dies, so a kill -9 never leaves a stale lock.
  class Lock {
   public:
    Lock(const Cache& c, const std::string& key);
    ~Lock();
    Lock(const Lock&) = delete;
    Lock& operator=(const Lock&) = delete;

   private:
    int fd_ = -1;
  };

 private:
  std::string dir_;
};

}  // namespace bs::cmp
