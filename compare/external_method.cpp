#include "external_method.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "hash.h"
#include "methods.h"

extern char** environ;

namespace bs::cmp {

namespace fs = std::filesystem;

ExternalSpec parse_external(const Fields& f, const std::string& base_dir) {
  ExternalSpec s;
  s.name = f.string("name");
  const nlohmann::json& cmd = f.array("command");
  if (cmd.empty()) f.fail("command", "needs the program and its arguments");
  for (const auto& a : cmd) {
    if (!a.is_string()) f.fail("command", "entries must be strings (the program, then its arguments; no shell)");
    s.command.push_back(a.get<std::string>());
  }
  if (s.command.front().empty()) f.fail("command", "the program name is empty");
  s.version = f.string("version", s.version);
  s.deterministic = f.boolean("deterministic", s.deterministic);
  s.budget_unit = f.string("budget_unit", s.budget_unit);
  s.channel = f.string("channel", "");
  s.timeout_s = f.has("timeout_s") ? f.number("timeout_s") : 0.0;
  require_range(f, "timeout_s", s.timeout_s, 0, 1e7);
  // The program's working directory: "working_dir" (relative to the sweep's
  // folder), else the sweep's folder; kept absolute so plans run anywhere.
  const fs::path wd(f.string("working_dir", "."));
  s.base_dir = fs::absolute(wd.is_absolute() ? wd : fs::path(base_dir.empty() ? "." : base_dir) / wd).lexically_normal().string();
  if (!fs::is_directory(s.base_dir)) f.fail("working_dir", fmt::format("'{}' is not a folder", s.base_dir));
  return s;
}

nlohmann::json external_json(const ExternalSpec& s) {
  return {{"command", s.command},         {"version", s.version}, {"deterministic", s.deterministic},
          {"budget_unit", s.budget_unit}, {"channel", s.channel}, {"timeout_s", s.timeout_s},
          {"working_dir", s.base_dir}};
}

namespace {

std::string last_lines(const std::string& path, int n) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) lines.push_back(l);
  std::string out;
  for (size_t i = lines.size() > static_cast<size_t>(n) ? lines.size() - n : 0; i < lines.size(); ++i)
    out += (out.empty() ? "" : " | ") + lines[i];
  return out.empty() ? "(no output)" : out;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

double meta_seconds(const Image& img, const std::string& key) {
  const auto it = img.meta.find(key);
  if (it == img.meta.end()) return -1;
  try {
    const double v = std::stod(it->second);
    return std::isfinite(v) && v >= 0 ? v : -1;
  } catch (const std::exception&) {
    return -1;
  }
}

class ExternalMethod final : public Method {
 public:
  ExternalMethod(ExternalSpec s, OutputKind kind) : s_(std::move(s)), kind_(kind) {
    std::string argv;
    for (const auto& a : s_.command) argv += a + '\0';
    version_ = "ext-" + s_.version + "-" + hash_hex(argv + s_.channel).substr(0, 12);
  }
  std::string name() const override { return s_.name; }
  bool produces_psi() const override { return kind_ == OutputKind::Psi; }
  bool deterministic() const override { return s_.deterministic; }
  std::string version() const override { return version_; }

  RunResult run(const Scene& scene, const RunSettings& st) const override {
    // A private folder (mkdtemp: a new name, mode 0700) so that no other user
    // of a shared /tmp can plant an out.exr, swap log.txt for a symlink or read
    // the scene.
    std::string tmpl = (fs::temp_directory_path() / "beamshaft-ext-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr)
      throw std::runtime_error(fmt::format("outside method '{}': cannot make a private temporary folder in {}: {}",
                                           s_.name, fs::temp_directory_path().string(), std::strerror(errno)));
    const fs::path dir = tmpl;
    struct Cleanup {
      fs::path p;
      ~Cleanup() {
        std::error_code ec;
        fs::remove_all(p, ec);
      }
    } cleanup{dir};
    const std::string scene_path = (dir / "scene.json").string(), out = (dir / "out.exr").string(),
                      log = (dir / "log.txt").string();
    atomic_write_text(scene_path, scene.effective.dump(2) + "\n");
    std::vector<std::string> args;
    for (const auto& a : s_.command) {
      std::string v = replace_all(a, "{scene}", scene_path);
      v = replace_all(v, "{out}", out);
      v = replace_all(v, "{budget}", std::to_string(st.samples));
      v = replace_all(v, "{seed}", std::to_string(st.seed));
      v = replace_all(v, "{threads}", std::to_string(st.threads > 0 ? st.threads : ThreadLimit::hardware_threads()));
      args.push_back(replace_all(v, "{kind}", to_string(kind_)));
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto started = fs::file_time_type::clock::now();
    const int status = spawn_and_wait(args, log);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    RunResult r;
    if (status == -2) {  // interrupted: nothing to keep
      r.interrupted = true;
      return r;
    }
    const std::string who = fmt::format("outside method '{}' ({})", s_.name, s_.command.front());
    if (status == -1) throw std::runtime_error(fmt::format("{}: lost track of the process", who));
    if (status == -3) throw std::runtime_error(fmt::format("{} ran over its timeout_s of {} s", who, s_.timeout_s));
    if (WIFSIGNALED(status))
      throw std::runtime_error(fmt::format("{} was killed by signal {}: {}", who, WTERMSIG(status), last_lines(log, 3)));
    if (WEXITSTATUS(status) != 0)
      throw std::runtime_error(fmt::format("{} exited with {}: {}", who, WEXITSTATUS(status), last_lines(log, 3)));
    std::error_code ec;
    const auto st_out = fs::symlink_status(out, ec);
    if (ec || !fs::exists(st_out)) throw std::runtime_error(fmt::format("{} wrote no EXR to {{out}}", who));
    // Only a regular file the program wrote itself is a result: not a link
    // to elsewhere, not something older than the run.
    if (!fs::is_regular_file(st_out))
      throw std::runtime_error(fmt::format("{}: {{out}} is not a regular file (a link or a device): refused", who));
    if (fs::last_write_time(out, ec) < started - std::chrono::seconds(1) || ec)
      throw std::runtime_error(fmt::format("{}: {{out}} predates the program's start: refused", who));
    const Image theirs = read_exr(out);
    const std::string vc = value_channel(kind_), ch = s_.channel.empty() ? vc : s_.channel;
    if (theirs.channel_index(ch) < 0)
      throw std::runtime_error(fmt::format("{} wrote no channel '{}' (set the method's \"channel\")", who, ch));
    r.out = Image(theirs.width, theirs.height);
    r.out.add_channel(vc) = theirs.channel(ch);
    if (theirs.channel_index(ch + ".var") >= 0) r.out.add_channel(vc + ".var") = theirs.channel(ch + ".var");
    r.out.meta = theirs.meta;
    r.out.meta["method"] = s_.name;
    r.out.meta["tool"] = "outside:" + s_.command.front();
    r.out.meta["seed"] = std::to_string(st.seed);
    const double self = meta_seconds(theirs, "wall_time_s");
    if (self >= 0) {
      r.run_seconds = self;
      r.out.meta["timing"] = "the program's own (beamshaft:wall_time_s)";
    } else {
      const Startup su = startup();
      r.run_seconds = std::max(0.0, wall - su.seconds);
      r.out.meta["timing"] = su.seconds > 0 ? fmt::format("whole program less {:.3g} s start-up of {}", su.seconds, su.what)
                                            : "whole program (start-up included)";
    }
    r.preprocess_seconds = std::max(0.0, meta_seconds(theirs, "preprocess_s"));
    r.samples_done = st.samples;
    return r;
  }

 private:
  struct Startup {
    double seconds = 0;  // 0 = not an interpreter we know how to start idle
    std::string what;
  };
  // The start-up of the command's interpreter, for a program that reports no
  // time of its own: the minimum of 3 idle runs (python3 -c pass, node -e '',
  // ...), measured once per method. Imports the program makes are still
  // counted; a compiled program's start-up is taken as 0.
  Startup startup() const {
    std::call_once(startup_once_, [this] {
      const std::string prog = s_.command.front();
      const std::string base = fs::path(prog).filename().string();
      std::vector<std::string> idle;
      if (base.rfind("python", 0) == 0 || base.rfind("pypy", 0) == 0) idle = {prog, "-c", "pass"};
      else if (base == "node" || base == "ruby" || base == "perl" || base == "julia") idle = {prog, "-e", ""};
      else if (base == "Rscript") idle = {prog, "-e", "0"};
      else if (base == "bash" || base == "sh" || base == "dash") idle = {prog, "-c", ":"};
      if (idle.empty()) return;
      std::string tmpl = (fs::temp_directory_path() / "beamshaft-ext-XXXXXX").string();
      if (::mkdtemp(tmpl.data()) == nullptr) return;
      double best = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3 && !interrupted(); ++k) {
        const std::string log = (fs::path(tmpl) / fmt::format("idle-{}.txt", k)).string();
        const auto t0 = std::chrono::steady_clock::now();
        int status = -1;
        try {
          status = spawn_and_wait(idle, log);
        } catch (const std::exception&) {
          break;
        }
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (status < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) break;
        best = std::min(best, t);
      }
      std::error_code ec;
      fs::remove_all(tmpl, ec);
      if (std::isfinite(best)) startup_ = {best, base};
    });
    return startup_;
  }

  // The exit status of waitpid, or -1 (waitpid failed), -2 (interrupted: the program got
  // SIGTERM), -3 (timed out: SIGKILL). A program that cannot start throws.
  int spawn_and_wait(const std::vector<std::string>& args, const std::string& log) const {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW, 0600);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    posix_spawn_file_actions_addchdir_np(&fa, s_.base_dir.c_str());
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    // Its own process group, so that a timeout or an interrupt ends the
    // program's children too (a shell script, a Python driver's renderer).
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    pid_t pid = 0;
    const int rc = posix_spawnp(&pid, argv[0], &fa, &attr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    if (rc != 0)
      throw std::runtime_error(fmt::format("outside method '{}': cannot start '{}': {}", s_.name, args.front(),
                                           std::strerror(rc)));
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    for (int sleep_ms = 1;; sleep_ms = std::min(50, 2 * sleep_ms)) {
      const pid_t w = ::waitpid(pid, &status, WNOHANG);
      if (w == pid) return status;
      if (w < 0 && errno != EINTR) return -1;
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const bool over = s_.timeout_s > 0 && t > s_.timeout_s;
      if (interrupted() || over) {
        ::kill(-pid, over ? SIGKILL : SIGTERM);
        while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
        ::kill(-pid, SIGKILL);  // what is left of the group after its leader ended
        return over ? -3 : -2;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
    }
  }

  ExternalSpec s_;
  OutputKind kind_;
  std::string version_;
  mutable std::once_flag startup_once_;
  mutable Startup startup_;
};

}  // namespace

std::shared_ptr<const Method> make_external_method(const ExternalSpec& spec, OutputKind kind) {
  return std::make_shared<ExternalMethod>(spec, kind);
}

}  // namespace bs::cmp
