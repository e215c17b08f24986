#pragma once
// Crash-safe and full-disk-safe output, and inputs that are regular files.
//
// Every output is written to a temporary in the destination's folder,
// "<stem>.tmp-<pid>-<random><ext>" (the extension last: image writers pick the
// format from it), created with O_CREAT | O_EXCL | O_NOFOLLOW and mode 0600:
// always a new file, never an existing one or a link planted under that name,
// unreadable to others while incomplete. Every write, the fsync and the close
// are checked and the size on disk is compared with the bytes meant (a full
// disk, or an error that only shows at close, fails the write instead of
// leaving a short file). Only then the temporary gets its final mode (that of
// the file it replaces, else 0666 less the umask), is renamed over the
// destination, and the folder is fsynced. On any failure the temporary is
// removed and the destination keeps its old content. A kill -9 leaves at most
// a temporary (".tmp-" in its name: never taken for a final output).
//
// A destination must be a regular file or absent: a directory, FIFO, device
// node, socket or symbolic link is refused (InputError), never replaced by a
// regular file. Inputs read through here (and read_exr, the scene and OBJ
// readers) must be regular files too: a FIFO blocks and /dev/zero never ends.
#include <sys/types.h>

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace bs {

// Writes bytes to path as above. Throws std::runtime_error naming path and the
// system's reason (e.g. "No space left on device"); InputError for a
// destination that is not a regular file.
void atomic_write_bytes(const std::string& path, std::string_view bytes);
void atomic_write_text(const std::string& path, const std::string& text);
// For writers that need a file name (a library writing by name, a hard link):
// runs write(tmp) on the freshly created temporary, which the writer may
// overwrite or replace. The writer must report its own failures by throwing;
// the result must be a regular file at tmp. Then fsync, rename, as above.
void atomic_write(const std::string& path, const std::function<void(const std::string& tmp)>& write);

// Several outputs of one run, replaced together: add() writes and verifies
// each temporary at once (so a full disk fails there, before any output is
// touched), commit() renames them all, in the order added. Outputs not
// committed (an exception, or no commit) are removed by the destructor. A
// rename that fails half way through commit() (rare: the data are already on
// disk) leaves the earlier outputs replaced and says so in its message.
class OutputSet {
 public:
  OutputSet() = default;
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  void add(const std::string& path, std::string_view bytes);
  void commit();

 private:
  struct Staged {
    std::string path, tmp;
  };
  std::vector<Staged> staged_;
};

// Throws InputError if path is not a regular file or absent (see above) or if
// a file cannot be created in its folder: checked before long work starts, so
// a bad --out fails in milliseconds.
void check_writable(const std::string& path);
// Throws InputError "<path>: no such file" or "<path>: not a regular file (a
// FIFO)" etc. Links are followed: a link to a regular file is a regular input.
void check_regular_input(const std::string& path);
std::string read_text_file(const std::string& path);  // throws InputError
std::string directory_of(const std::string& path);

namespace testing {
// The write(2) the output functions call, for tests that inject failures
// (ENOSPC after so many bytes). nullptr restores ::write. Returns the previous.
using WriteFunction = ssize_t (*)(int fd, const void* buf, size_t n);
WriteFunction set_write_function(WriteFunction f);
}  // namespace testing

}  // namespace bs
