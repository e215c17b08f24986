#include "fileio.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "error.h"

namespace bs {

namespace fs = std::filesystem;

static std::string temp_name(const std::string& path) {
  // Keep the extension last: image writers pick the format from it.
  const fs::path p(path);
  return (p.parent_path() / (p.stem().string() + fmt::format(".tmp-{}", ::getpid()) + p.extension().string())).string();
}

void atomic_write(const std::string& path, const std::function<void(const std::string& tmp)>& write) {
  const std::string tmp = temp_name(path);
  try {
    write(tmp);
    const int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void atomic_write_text(const std::string& path, const std::string& text) {
  atomic_write(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw std::runtime_error(fmt::format("cannot write '{}'", path));
  });
}

void check_writable(const std::string& path) {
  if (path.empty()) throw InputError("output path is empty");
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw InputError(fmt::format("output '{}' is a directory", path));
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(dir, ec)) throw InputError(fmt::format("output folder '{}' does not exist", dir.string()));
  const std::string probe = (dir / fmt::format(".beamshaft-probe-{}", ::getpid())).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) throw InputError(fmt::format("output folder '{}' is not writable", dir.string()));
  ::close(fd);
  ::unlink(probe.c_str());
}

std::string read_text_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(fmt::format("{}: no such file", path));
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(fmt::format("{}: cannot open", path));
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string directory_of(const std::string& path) {
  const fs::path p = fs::path(path).parent_path();
  return p.empty() ? std::string(".") : p.string();
}

}  // namespace bs
