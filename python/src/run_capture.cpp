#include "run_capture.h"

#include <Python.h>
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "core/util/interrupt.h"

namespace bs::py {
namespace {

std::mutex g_run_mu;  // one run at a time: fd 2 and TBB's thread limit are process-wide

// fd 2 redirected to a pty (or a pipe) for the lifetime of the object; a
// thread collects what is written.
class StderrCapture {
 public:
  StderrCapture() {
    int write_end = -1;
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ >= 0 && ::grantpt(master_) == 0 && ::unlockpt(master_) == 0) {
      char name[128];
      if (::ptsname_r(master_, name, sizeof name) == 0) write_end = ::open(name, O_RDWR | O_NOCTTY);
      if (write_end >= 0) {
        termios t{};
        if (::tcgetattr(write_end, &t) == 0) {
          ::cfmakeraw(&t);  // no "\n" -> "\r\n", no echo
          ::tcsetattr(write_end, TCSANOW, &t);
        }
      }
    }
    if (write_end < 0) {  // no pty: a pipe (Progress then prints a plain line every ~10 s)
      if (master_ >= 0) ::close(master_);
      int p[2];
      if (::pipe(p) != 0) { master_ = -1; return; }
      master_ = p[0];
      write_end = p[1];
    }
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    if (saved_ < 0 || ::dup2(write_end, STDERR_FILENO) < 0) {
      ::close(write_end);
      ::close(master_);
      if (saved_ >= 0) ::close(saved_);
      master_ = saved_ = -1;
      return;
    }
    ::close(write_end);
    reader_ = std::thread([this] {
      char buf[4096];
      for (;;) {
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n <= 0) break;  // EOF (pipe) or EIO (pty) once fd 2 is restored
        std::lock_guard<std::mutex> lock(mu_);
        text_.append(buf, static_cast<size_t>(n));
      }
    });
  }
  ~StderrCapture() { restore(); }

  // Puts the old fd 2 back and waits for the reader to see the end.
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);  // closes the last write end
    ::close(saved_);
    saved_ = -1;
    if (reader_.joinable()) reader_.join();
    ::close(master_);
    master_ = -1;
  }
  std::string take() {
    std::lock_guard<std::mutex> lock(mu_);
    std::string s;
    s.swap(text_);
    return s;
  }

 private:
  int master_ = -1, saved_ = -1;
  std::thread reader_;
  std::mutex mu_;
  std::string text_;
};

// Splits captured text into lines for the sink: "\n" ends a line to keep;
// "\r" ends a bar redraw (only the newest redraw of a batch is shown); the
// unterminated tail is the bar being drawn and is shown when it changes.
class LineSplitter {
 public:
  explicit LineSplitter(const LineSink& sink) : sink_(sink) {}
  void feed(const std::string& s, bool flush) {
    pending_ += s;
    std::string bar;
    size_t start = 0;
    for (size_t i = 0; i < pending_.size(); ++i) {
      const char c = pending_[i];
      if (c != '\n' && c != '\r') continue;
      std::string seg = pending_.substr(start, i - start);
      start = i + 1;
      if (c == '\n') {
        if (!seg.empty() || bar.empty()) emit(seg, true);
        bar.clear();
        shown_.clear();
      } else if (!seg.empty()) {
        bar = seg;
      }
    }
    pending_.erase(0, start);
    if (!pending_.empty()) bar = pending_;
    if (flush && !pending_.empty()) {
      emit(pending_, true);
      pending_.clear();
    } else if (!bar.empty() && bar != shown_) {
      emit(bar, false);
      shown_ = bar;
    }
  }

 private:
  void emit(const std::string& line, bool final_line) {
    if (sink_) sink_(line, final_line);
  }
  const LineSink& sink_;
  std::string pending_, shown_;
};

}  // namespace

CaptureResult run_captured(const std::function<RunResult()>& work, const LineSink& sink) {
  CaptureResult out;
  std::unique_lock<std::mutex> run_lock(g_run_mu, std::defer_lock);
  {
    PyThreadState* ts = PyEval_SaveThread();  // do not hold the GIL while waiting for another run
    run_lock.lock();
    PyEval_RestoreThread(ts);
  }
  set_interrupted(false);
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  std::exception_ptr error;
  std::optional<StderrCapture> capture;
  if (sink) capture.emplace();
  LineSplitter lines(sink);

  std::thread worker([&] {
    try {
      out.result = work();
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mu);
    done = true;
    cv.notify_all();
  });
  for (;;) {
    bool finished;
    {
      PyThreadState* ts = PyEval_SaveThread();
      std::unique_lock<std::mutex> lock(mu);
      finished = cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return done; });
      lock.unlock();
      PyEval_RestoreThread(ts);
    }
    if (finished) break;
    // Python's SIGINT handler only sets a flag; this runs it. The estimators
    // poll bs::interrupted() and return what they have.
    if (!out.python_interrupt && PyErr_CheckSignals() != 0) {
      PyErr_Clear();
      out.python_interrupt = true;
      set_interrupted(true);
    }
    if (capture) {
      try {
        lines.feed(capture->take(), false);
      } catch (...) {
        // A sink that raises must not leave the worker running: keep waiting.
      }
    }
  }
  worker.join();
  if (capture) {
    capture->restore();
    try {
      lines.feed(capture->take(), true);
    } catch (...) {
    }
  }
  set_interrupted(false);
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace bs::py
