#include "eocal/output_files.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <mutex>
#include <optional>

#include "eocal/error.h"

namespace eocal {
namespace {

// Temporary files of this process, removed by RemoveTemporaryOutputs() (async-signal-safe:
// fixed slots, unlink only; the program's own signal handler may call it). The flags are apart
// from the paths: a scan of the flags reads one page, not one page per slot (each a page fault in
// a fresh process: 64 of them were a tenth of a small survey's calibration).
constexpr int kSlots = 64;
volatile sig_atomic_t g_slot_used[kSlots];
char g_slot_path[kSlots][PATH_MAX + 32];
std::mutex g_slots_mutex;
// The program's observer of each staged temporary (SetStagedOutputObserver), or null.
std::atomic<StagedOutputObserver> g_staged_observer{nullptr};

void Register(const std::string& path) {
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

// Creates a new file `target`.tmp.XXXXXX (six random letters and digits), exclusively, with mode
// 0666 less the process's umask, as any new file: the kernel applies the umask, which is never
// read or changed here. Returns the descriptor (-1 with errno on failure) and the name.
int CreateTemporary(const std::string& target, std::string* name) {
  static constexpr char kLetters[] =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  static std::atomic<uint64_t> counter{0};
  uint64_t state = (static_cast<uint64_t>(::getpid()) << 32) ^
                   static_cast<uint64_t>(reinterpret_cast<uintptr_t>(name)) ^
                   (counter.fetch_add(1) * 0x9E3779B97F4A7C15ull);
  for (int attempt = 0; attempt < 100; ++attempt) {
    struct timespec now;
    ::clock_gettime(CLOCK_REALTIME, &now);
    state ^= static_cast<uint64_t>(now.tv_nsec) + (state << 7);
    std::string suffix(6, 'x');
    for (char& c : suffix) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      c = kLetters[(state >> 33) % (sizeof(kLetters) - 1)];
    }
    *name = target + ".tmp." + suffix;
    const int fd = ::open(name->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

// A file that replaces `target` keeps its permissions and group (a new file: the umask's, as any
// new file). The group only where the process may give it (its own groups, or root).
void KeepModeAndGroupOf(const std::string& target, int fd) {
  struct stat st;
  if (::stat(target.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return;
  ::fchmod(fd, st.st_mode & 07777);
  struct stat mine;
  if (::fstat(fd, &mine) == 0 && mine.st_gid != st.st_gid) {
    if (::fchown(fd, static_cast<uid_t>(-1), st.st_gid) == 0) ::fchmod(fd, st.st_mode & 07777);
  }
}

// Writes the pieces of produce() to a fresh temporary beside `target`; returns its path
// (registered).
std::string WriteTemporary(const std::string& target,
                           const std::function<void(const OutputFiles::Writer&)>& produce,
                           bool sync) {
  std::string tmp;
  const int fd = CreateTemporary(target, &tmp);
  if (fd >= 0) KeepModeAndGroupOf(target, fd);
  if (fd < 0)
    Fail(target, std::string("cannot create the output file: ") + std::strerror(errno),
         "check that the directory exists and is writable");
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
  // Two names of one file: the same device and inode, or (for a file that does not exist yet,
  // also behind a dangling symlink or a chain of them) the same final target.
  auto same = [](const Entry& a, const Entry& b) {
    if (a.path == "-" || b.path == "-") return a.path == b.path;
    const std::optional<FileId> ia = IdOf(a.path), ib = IdOf(b.path);
    if (ia && ib) return *ia == *ib;
    const std::string& ta = a.target.empty() ? a.path : a.target;
    const std::string& tb = b.target.empty() ? b.path : b.target;
    return Canonical(ta) == Canonical(tb);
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
    if (const StagedOutputObserver observer = g_staged_observer.load()) observer(e->temporary);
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

void RemoveTemporaryOutputs() {
  for (int k = 0; k < kSlots; ++k)
    if (g_slot_used[k]) ::unlink(g_slot_path[k]);
}

void SetStagedOutputObserver(StagedOutputObserver observer) { g_staged_observer.store(observer); }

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
