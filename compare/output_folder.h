#pragma once
// An output folder (docs/compare-output.md) belongs to one compare run or
// collect at a time: OutputFolder takes an exclusive, non-blocking flock on
// <out>/.compare.lock (opened without following links), so a second run into
// the same folder stops at once with a message instead of mixing its files
// in. The kernel drops the lock when the holder dies. While it holds the
// lock, temporaries a killed run left (core/util/fileio.cpp's "<stem>.tmp-<pid>-<hex>")
// are removed, and collect removes configuration folders of other sweeps.
#include <string>

namespace bs::cmp {

class OutputFolder {
 public:
  explicit OutputFolder(const std::string& dir);  // creates it; throws InputError if busy or unusable
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  const std::string& dir() const { return dir_; }
  size_t stale_temporaries_removed() const { return stale_; }

 private:
  std::string dir_;
  int fd_ = -1;
  size_t stale_ = 0;
};

// True for the names core's atomic writes give their temporaries.
bool is_temporary_name(const std::string& name);

}  // namespace bs::cmp
