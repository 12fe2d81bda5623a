#include "eocal/output_files.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>

#include "eocal/error.h"

namespace eocal {
namespace {

// Temporary files of this process, removed by the SIGINT/SIGTERM handler (async-signal-safe:
// fixed slots, unlink only). The flags are apart from the paths: a scan of the flags reads one
// page, not one page per slot (each a page fault in a fresh process: 64 of them were a tenth of a
// small survey's calibration).
constexpr int kSlots = 64;
volatile sig_atomic_t g_slot_used[kSlots];
char g_slot_path[kSlots][PATH_MAX + 32];
std::mutex g_slots_mutex;

extern "C" void RemoveTemporariesAndReraise(int sig) {
  for (int k = 0; k < kSlots; ++k)
    if (g_slot_used[k]) ::unlink(g_slot_path[k]);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void InstallHandlersOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction old;
      if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
      struct sigaction sa;
      std::memset(&sa, 0, sizeof(sa));
      sa.sa_handler = RemoveTemporariesAndReraise;
      sigemptyset(&sa.sa_mask);
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

void Register(const std::string& path) {
  InstallHandlersOnce();
  std::lock_guard<std::mutex> lock(g_slots_mutex);
  if (path.size() >= sizeof(g_slot_path[0])) return;
  for (int k = 0; k < kSlots; ++k) {
    if (g_slot_used[k]) continue;
    std::memcpy(g_slot_path[k], path.c_str(), path.size() + 1);
    g_slot_used[k] = 1;
    return;
  }
}

void Unregister(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_slots_mutex);
  for (int k = 0; k < kSlots; ++k)
    if (g_slot_used[k] && path == g_slot_path[k]) g_slot_used[k] = 0;
}

[[noreturn]] void Fail(const std::string& path, const std::string& what, const std::string& hint) {
  throw Error(SourceLocation{path, 0, 0}, what, hint);
}

struct FileId {
  dev_t dev;
  ino_t ino;
  bool operator==(const FileId& o) const { return dev == o.dev && ino == o.ino; }
};

std::optional<FileId> IdOf(const std::string& path) {
  struct stat st;
  if (path == "-" || ::stat(path.c_str(), &st) != 0) return std::nullopt;
  return FileId{st.st_dev, st.st_ino};
}

std::string DirectoryOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// The canonical spelling of a path that may not exist yet: realpath of its directory + its name.
std::string Canonical(const std::string& path) {
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf) != nullptr) return buf;
  if (::realpath(DirectoryOf(path).c_str(), buf) == nullptr) return path;
  const size_t slash = path.rfind('/');
  return std::string(buf) + "/" + (slash == std::string::npos ? path : path.substr(slash + 1));
}

bool IsDirect(const std::string& path) {
  if (path == "-" || path == "/dev/stdout") return true;
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode));
}

// The file a regular output replaces: the path itself, or the final target of a symlink (which
// may not exist yet: a symlink to a new file in an existing directory).
std::string TargetOf(const std::string& path) {
  std::string current = path;
  for (int depth = 0; depth < 40; ++depth) {
    struct stat st;
    if (::lstat(current.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return current;
    char buf[PATH_MAX];
    const ssize_t n = ::readlink(current.c_str(), buf, sizeof(buf) - 1);
    if (n <= 0) break;
    buf[n] = '\0';
    current = buf[0] == '/' ? std::string(buf) : DirectoryOf(current) + "/" + buf;
  }
  Fail(path, "the output is a symlink loop", "point the symlink at a file, or remove it");
}

void WriteAll(int fd, std::string_view contents, const std::string& path, const char* what) {
  size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      Fail(path, std::string(what) + ": " + std::strerror(n < 0 ? errno : EIO),
           "check the free disk space and the permissions; the previous file (if any) is "
           "untouched");
    done += static_cast<size_t>(n);
  }
}

// The process's umask, read once (umask() can only be read by setting it, which would race with
// threads writing files, e.g. `eocal batch`'s).
mode_t ProcessUmask() {
  static const mode_t mask = [] {
    const mode_t m = ::umask(0);
    ::umask(m);
    return m;
  }();
  return mask;
}

// Writes the pieces of produce() to a fresh temporary beside `target`; returns its path
// (registered).
std::string WriteTemporary(const std::string& target,
                           const std::function<void(const OutputFiles::Writer&)>& produce,
                           bool sync) {
  std::string tmpl = target + ".tmp.XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0)
    Fail(target, std::string("cannot create the output file: ") + std::strerror(errno),
         "check that the directory exists and is writable");
  const std::string tmp(name.data());
  Register(tmp);
  try {
    off_t written = 0, flushed = 0;
    produce([&](std::string_view piece) {
      WriteAll(fd, piece, target, "cannot write the output file");
      written += static_cast<off_t>(piece.size());
#ifdef SYNC_FILE_RANGE_WRITE
      // Start the write-back of every 8 MiB written, so that the final fsync of a large output
      // waits for little more than its tail (the disk writes while the rest is produced).
      if (sync && written - flushed >= (off_t{1} << 23)) {
        ::sync_file_range(fd, flushed, written - flushed, SYNC_FILE_RANGE_WRITE);
        flushed = written;
      }
#endif
    });
    if (sync && ::fsync(fd) != 0)
      Fail(target, std::string("cannot flush the output file: ") + std::strerror(errno),
           "check the free disk space");
    // mkstemp creates 0600; give the file the usual permissions (subject to the umask).
    ::fchmod(fd, 0666 & ~ProcessUmask());
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    Unregister(tmp);
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    Unregister(tmp);
    Fail(target, std::string("cannot close the output file: ") + std::strerror(err), "");
  }
  return tmp;
}

void WriteDirect(const std::string& path, std::string_view contents) {
  if (path == "-" || path == "/dev/stdout") {
    std::fflush(stdout);
    WriteAll(STDOUT_FILENO, contents, path == "-" ? "standard output" : path,
             "cannot write to standard output");
    return;
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND);
  if (fd < 0) Fail(path, std::string("cannot open the output: ") + std::strerror(errno), "");
  try {
    WriteAll(fd, contents, path, "cannot write the output");
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

}  // namespace

OutputFiles::~OutputFiles() {
  for (Entry& e : outputs_) {
    if (e.temporary.empty()) continue;
    ::unlink(e.temporary.c_str());
    Unregister(e.temporary);
  }
}

void OutputFiles::AddInput(const std::string& flag, const std::string& path) {
  if (!path.empty()) inputs_.push_back(Entry{flag, path, "", "", "", false, false});
}

void OutputFiles::AddOutput(const std::string& flag, const std::string& path) {
  if (path.empty()) return;
  Entry e{flag, path, "", "", "", IsDirect(path), false};
  if (!e.is_direct) e.target = TargetOf(path);
  outputs_.push_back(e);
}

const std::string& OutputFiles::PathOf(const std::string& flag) const {
  static const std::string kNone;
  for (const Entry& e : outputs_)
    if (e.flag == flag) return e.path;
  return kNone;
}

OutputFiles::Entry* OutputFiles::Find(const std::string& flag) {
  for (Entry& e : outputs_)
    if (e.flag == flag) return &e;
  return nullptr;
}

bool OutputFiles::WritesToStandardOutput() const {
  for (const Entry& o : outputs_)
    if (o.path == "-" || o.path == "/dev/stdout") return true;
  return false;
}

void OutputFiles::Check() const {
  auto same = [](const Entry& a, const Entry& b) {
    if (a.path == "-" || b.path == "-") return a.path == b.path;
    const std::optional<FileId> ia = IdOf(a.path), ib = IdOf(b.path);
    if (ia && ib) return *ia == *ib;
    return Canonical(a.path) == Canonical(b.path);
  };
  for (size_t k = 0; k < outputs_.size(); ++k) {
    const Entry& o = outputs_[k];
    for (const Entry& in : inputs_)
      if (same(o, in) && !(o.path == "-" && in.path == "-"))
        Fail(o.path, o.flag + " names the same file as " + in.flag + " (" + in.path + ")",
             "an output never replaces an input: write to another file");
    for (size_t j = 0; j < k; ++j)
      if (same(o, outputs_[j]) && !(o.is_direct && o.path != "-"))
        Fail(o.path, o.flag + " and " + outputs_[j].flag + " name the same file",
             "give each output its own file");
    if (o.is_direct) continue;
    struct stat st;
    if (::stat(o.target.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
      Fail(o.path, o.flag + " is a directory", "give a file name inside it");
    const std::string dir = DirectoryOf(o.target);
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      Fail(o.path, o.flag + ": the directory " + dir + " does not exist",
           "create the directory first, or write elsewhere");
    if (::access(dir.c_str(), W_OK) != 0)
      Fail(o.path, o.flag + ": the directory " + dir + " is not writable",
           "write elsewhere, or change the directory's permissions");
  }
}

void OutputFiles::Stage(const std::string& flag, std::string_view contents) {
  StageStream(flag, [&](const Writer& write) { write(contents); });
}

void OutputFiles::StageStream(const std::string& flag,
                              const std::function<void(const Writer&)>& produce) {
  Entry* e = Find(flag);
  if (e == nullptr) throw Error("internal: output " + flag + " was not added");
  if (e->is_direct) {
    e->direct.clear();
    produce([&](std::string_view piece) { e->direct.append(piece); });
  } else {
    if (!e->temporary.empty()) {
      ::unlink(e->temporary.c_str());
      Unregister(e->temporary);
    }
    e->temporary = WriteTemporary(e->target, produce, sync_);
    // Fault injection for the tests: EOCAL_TEST_SIGNAL_AFTER_STAGE=N raises signal N once a
    // temporary file is complete (the handler must remove it; the target stays untouched).
    if (const char* sig = std::getenv("EOCAL_TEST_SIGNAL_AFTER_STAGE")) ::raise(std::atoi(sig));
  }
  e->staged = true;
}

void OutputFiles::Commit() {
  // Direct outputs first (they cannot be undone, but a failure leaves every file untouched), then
  // the renames.
  for (Entry& e : outputs_)
    if (e.staged && e.is_direct) WriteDirect(e.path, e.direct);
  for (Entry& e : outputs_) {
    if (!e.staged || e.is_direct) continue;
    if (std::rename(e.temporary.c_str(), e.target.c_str()) != 0) {
      const int err = errno;
      Fail(e.path, std::string("cannot rename the output file into place: ") + std::strerror(err),
           "is the output path a directory?");
    }
    Unregister(e.temporary);
    e.temporary.clear();
  }
}

void WriteFileAtomically(const std::string& path, std::string_view contents) {
  if (path.empty()) throw Error("empty output path", "give a file name");
  OutputFiles out;
  out.AddOutput("output", path);
  out.Stage("output", contents);
  out.Commit();
}

void SyncFileSystemOf(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::syncfs(fd) != 0) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw Error(path + ": cannot flush the written files to the disk: " + std::strerror(err),
                "check the free disk space");
  }
  ::close(fd);
}

}  // namespace eocal
