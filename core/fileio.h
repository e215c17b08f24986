#pragma once
// Crash-safe output: everything is written to "<path>.tmp-<pid>" in the same
// folder and renamed over <path> only once complete, so a kill -9 never leaves
// a truncated file under a final name.
#include <functional>
#include <string>

namespace bs {

// Runs write(tmp_path), fsyncs, then renames tmp_path to path. On exception the
// temporary is removed and the exception rethrown; `path` is untouched.
void atomic_write(const std::string& path, const std::function<void(const std::string& tmp)>& write);
void atomic_write_text(const std::string& path, const std::string& text);
// Throws InputError if a file cannot be created in path's folder (checked
// before long work starts, so an unwritable --out fails in milliseconds).
void check_writable(const std::string& path);
std::string read_text_file(const std::string& path);  // throws InputError
std::string directory_of(const std::string& path);

}  // namespace bs
