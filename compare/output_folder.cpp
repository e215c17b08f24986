#include "output_folder.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <regex>

#include "core/util/error.h"

namespace bs::cmp {

namespace fs = std::filesystem;

bool is_temporary_name(const std::string& name) {
  static const std::regex form(R"(.*\.tmp-[0-9]+-[0-9a-f]{16}(\.[A-Za-z0-9]+)?)");
  return std::regex_match(name, form);
}

namespace {

// Temporaries in the folder and one level below (configs/<id>/ holds the EXRs).
size_t remove_stale(const fs::path& dir) {
  size_t n = 0;
  std::error_code ec;
  auto sweep_folder = [&](const fs::path& d) {
    for (const auto& e : fs::directory_iterator(d, ec)) {
      if (!e.is_regular_file(ec) || e.is_symlink(ec) || !is_temporary_name(e.path().filename().string())) continue;
      if (fs::remove(e.path(), ec)) ++n;
    }
  };
  sweep_folder(dir);
  const fs::path configs = dir / "configs";
  if (fs::is_directory(fs::symlink_status(configs, ec)))
    for (const auto& e : fs::directory_iterator(configs, ec))
      if (fs::is_directory(fs::symlink_status(e.path(), ec))) sweep_folder(e.path());
  return n;
}

}  // namespace

OutputFolder::OutputFolder(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!fs::is_directory(dir_)) throw InputError(fmt::format("output folder '{}' cannot be created", dir_));
  const std::string p = (fs::path(dir_) / ".compare.lock").string();
  fd_ = ::open(p.c_str(), O_CREAT | O_RDWR | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw InputError(fmt::format("cannot open the output folder's lock '{}': {}", p, std::strerror(errno)));
  while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK)
      throw InputError(fmt::format("output folder '{}' is being written by another compare: wait for it to finish, "
                                   "or give another --out", dir_));
    throw InputError(fmt::format("cannot lock '{}': {}", p, std::strerror(e)));
  }
  stale_ = remove_stale(dir_);
}

OutputFolder::~OutputFolder() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the flock
}

}  // namespace bs::cmp
