#include "core/util/fileio.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "core/util/error.h"

namespace bs {

namespace fs = std::filesystem;

namespace {

std::atomic<testing::WriteFunction> g_write{nullptr};

std::string reason(int err) { return std::strerror(err); }

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
  throw std::runtime_error(fmt::format("cannot write '{}': {}: {}", path, what, reason(err)));
}

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  if (S_ISLNK(m)) return "a symbolic link";
  return "not a regular file";
}

// The destination must be absent or a regular file (not followed if a link:
// renaming over a link would replace the link, not the file it names).
void check_destination(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;  // absent (or unreachable: creating the temporary will say)
  if (!S_ISREG(st.st_mode))
    throw InputError(fmt::format("output '{}' is {}, not a regular file: refused (it would be replaced by one)", path,
                                 kind_of(st.st_mode)));
}

mode_t current_umask() {
  // /proc/self/status has it without the race of umask(2)'s set-and-restore.
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("Umask:", 0) == 0) return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
  return 022;
}

// The mode the output gets: that of the file it replaces, else what a plain
// creation would give.
mode_t final_mode(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) return st.st_mode & 0777;
  return 0666 & ~current_umask();
}

std::string folder_of(const std::string& path) {
  const fs::path p = fs::path(path).parent_path();
  return p.empty() ? std::string(".") : p.string();
}

struct Temp {
  std::string path;
  int fd = -1;
  dev_t dev = 0;
  ino_t ino = 0;
};

// A new file next to `path` (mkstemps with the extension kept last).
Temp create_temp(const std::string& path, const std::string& tag = ".tmp-") {
  static thread_local std::mt19937_64 rng{std::random_device{}() ^ (static_cast<uint64_t>(::getpid()) << 32)};
  const fs::path p(path);
  std::string stem = p.stem().string();
  const std::string ext = p.extension().string();
  // Stay within NAME_MAX (255) however long the output's own name is.
  const size_t room = 255 - std::min<size_t>(255, ext.size() + tag.size() + 30);
  if (stem.size() > room) stem.resize(room);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const std::string name = fmt::format("{}{}{}-{:016x}{}", stem, tag, ::getpid(), rng(), ext);
    Temp t;
    t.path = (p.parent_path() / name).string();
    t.fd = ::open(t.path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (t.fd >= 0) {
      struct stat st {};
      ::fstat(t.fd, &st);
      t.dev = st.st_dev;
      t.ino = st.st_ino;
      return t;
    }
    if (errno != EEXIST) fail(path, fmt::format("cannot create a temporary file in '{}'", folder_of(path)), errno);
  }
  fail(path, "cannot find a free temporary name", EEXIST);
}

void write_all(int fd, std::string_view bytes, const std::string& path) {
  const testing::WriteFunction w = g_write.load();
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = w ? w(fd, bytes.data() + done, bytes.size() - done) : ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(path, "write", errno);
    if (n == 0) fail(path, "write", ENOSPC);  // no progress on a regular file: treat as full
    done += static_cast<size_t>(n);
  }
}

// fsync and close, each checked; on NFS and some others a full disk or an I/O
// error shows only here.
void sync_and_close(int& fd, const std::string& path, off_t expect_size = -1) {
  if (::fsync(fd) != 0) fail(path, "fsync", errno);
  if (expect_size >= 0) {
    struct stat st {};
    if (::fstat(fd, &st) != 0) fail(path, "fstat", errno);
    if (st.st_size != expect_size)
      throw std::runtime_error(
          fmt::format("cannot write '{}': {} bytes on disk, {} written", path, st.st_size, expect_size));
  }
  const int f = fd;
  fd = -1;
  if (::close(f) != 0) fail(path, "close", errno);
}

void sync_folder(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // the rename is done; nothing to make durable through
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems cannot fsync a folder (EINVAL): the rename stands.
  if (rc != 0 && err != EINVAL && err != ENOTSUP && err != EROFS) fail(dir, "fsync of the folder", err);
}

void discard(Temp& t) {
  if (t.fd >= 0) ::close(t.fd);
  t.fd = -1;
  if (!t.path.empty()) ::unlink(t.path.c_str());
}

// Writes, verifies and closes a temporary for path holding bytes.
Temp stage(const std::string& path, std::string_view bytes) {
  check_destination(path);
  const mode_t mode = final_mode(path);
  Temp t = create_temp(path);
  try {
    write_all(t.fd, bytes, path);
    if (::fchmod(t.fd, mode) != 0) fail(path, "fchmod", errno);
    sync_and_close(t.fd, path, static_cast<off_t>(bytes.size()));
  } catch (...) {
    discard(t);
    throw;
  }
  return t;
}

void replace(const std::string& tmp, const std::string& path) {
  check_destination(path);  // again: it may have become a FIFO during a long run
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail(path, "rename", errno);
}

}  // namespace

namespace testing {
WriteFunction set_write_function(WriteFunction f) { return g_write.exchange(f); }
}  // namespace testing

void atomic_write_bytes(const std::string& path, std::string_view bytes) {
  Temp t = stage(path, bytes);
  try {
    replace(t.path, path);
  } catch (...) {
    discard(t);
    throw;
  }
  sync_folder(folder_of(path));
}

void atomic_write_text(const std::string& path, const std::string& text) { atomic_write_bytes(path, text); }

void atomic_write(const std::string& path, const std::function<void(const std::string& tmp)>& write) {
  check_destination(path);
  const mode_t mode = final_mode(path);
  Temp t = create_temp(path);
  ::close(t.fd);
  t.fd = -1;
  try {
    write(t.path);
    // The writer wrote by name: open what is there now, never through a link.
    t.fd = ::open(t.path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (t.fd < 0) fail(path, "the writer left no file", errno);
    struct stat st {};
    if (::fstat(t.fd, &st) != 0) fail(path, "fstat", errno);
    if (!S_ISREG(st.st_mode)) throw std::runtime_error(fmt::format("cannot write '{}': the writer left {}", path, kind_of(st.st_mode)));
    // Our own file gets the final mode; a file the writer linked in (compare's
    // cache placement) keeps the mode it has.
    if (st.st_dev == t.dev && st.st_ino == t.ino && ::fchmod(t.fd, mode) != 0) fail(path, "fchmod", errno);
    sync_and_close(t.fd, path);
    replace(t.path, path);
  } catch (...) {
    discard(t);
    throw;
  }
  sync_folder(folder_of(path));
}

OutputSet::~OutputSet() {
  for (const Staged& s : staged_) ::unlink(s.tmp.c_str());
}

void OutputSet::add(const std::string& path, std::string_view bytes) {
  Temp t = stage(path, bytes);
  staged_.push_back({path, t.path});
}

void OutputSet::commit() {
  std::set<std::string> folders;
  for (size_t i = 0; i < staged_.size(); ++i) {
    try {
      replace(staged_[i].tmp, staged_[i].path);
    } catch (const std::exception& e) {
      staged_.erase(staged_.begin(), staged_.begin() + static_cast<std::ptrdiff_t>(i));  // renamed: nothing to remove
      if (i == 0) throw;
      throw std::runtime_error(fmt::format("{} (after {} of {} outputs were replaced)", e.what(), i, i + staged_.size()));
    }
    folders.insert(folder_of(staged_[i].path));
  }
  staged_.clear();
  for (const std::string& d : folders) sync_folder(d);
}

void check_writable(const std::string& path) {
  if (path.empty()) throw InputError("output path is empty");
  const fs::path p(path);
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) throw InputError(fmt::format("output '{}' is a directory", path));
  check_destination(path);
  std::error_code ec;
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(dir, ec)) throw InputError(fmt::format("output folder '{}' does not exist", dir.string()));
  Temp probe;
  try {
    probe = create_temp((dir / ".beamshaft-probe").string(), "-");
  } catch (const std::runtime_error&) {
    throw InputError(fmt::format("output folder '{}' is not writable", dir.string()));
  }
  discard(probe);
}

void check_regular_input(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(fmt::format("{}: no such file", path));
  if (!S_ISREG(st.st_mode)) {
    const char* k = kind_of(st.st_mode);
    throw InputError(std::strcmp(k, "not a regular file") == 0 ? fmt::format("{}: not a regular file", path)
                                                                 : fmt::format("{}: not a regular file ({})", path, k));
  }
}

std::string read_text_file(const std::string& path) {
  check_regular_input(path);
  // O_NONBLOCK: should a FIFO be swapped in after the check, open does not
  // wait for a writer; fstat on what was opened then refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw InputError(fmt::format("{}: cannot open: {}", path, reason(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(fmt::format("{}: not a regular file", path));
  }
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw InputError(fmt::format("{}: cannot read: {}", path, reason(err)));
    }
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return text;
}

std::string directory_of(const std::string& path) {
  const fs::path p = fs::path(path).parent_path();
  return p.empty() ? std::string(".") : p.string();
}

}  // namespace bs
