// Reading an input file whole (io/file_text.h).
#include "io/file_text.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include "eocal/error.h"

namespace eocal {

namespace {

[[noreturn]] void TooLarge(const std::string& path, size_t max_bytes) {
  throw Error(SourceLocation{path, 0, 0},
              "the input is larger than " + std::to_string(max_bytes >> 20) + " MiB",
              "raise the limit with --max_input_mb (or check that this is the right file)");
}

// Reads a stream of unknown size in chunks, up to max_bytes; a NUL byte stops it (binary data).
void ReadStream(int fd, const std::string& path, size_t max_bytes, std::string* data) {
  std::vector<char> buf(1 << 20);
  while (true) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw Error(SourceLocation{path, 0, 0}, std::string("read error: ") + std::strerror(errno));
    if (n == 0) return;
    if (std::memchr(buf.data(), '\0', n) != nullptr)
      throw Error(SourceLocation{path, 0, 0}, "binary data (NUL byte): this is not a text file",
                  "give the input as UTF-8 text");
    if (data->size() + n > max_bytes) TooLarge(path, max_bytes);
    data->append(buf.data(), n);
  }
}

}  // namespace

namespace {

// The input `path` opened once ("-" is standard input); throws naming it when it cannot be.
int OpenInput(const std::string& path, const std::string& name) {
  const int fd = path == "-" ? STDIN_FILENO : ::open(path.c_str(), O_RDONLY);
  if (fd < 0)
    throw Error(SourceLocation{name, 0, 0}, std::string("cannot open: ") + std::strerror(errno),
                "check the path");
  return fd;
}

// Everything on the open `fd`: a regular file by its size, then whatever it grew by; a stream
// to its end.
std::string ReadOpenInput(int fd, const std::string& name, size_t max_bytes) {
  struct stat st;
  std::string data;
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode))
    throw Error(SourceLocation{name, 0, 0}, "is a directory", "give a file");
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    if (static_cast<size_t>(st.st_size) > max_bytes) TooLarge(name, max_bytes);
    data.resize(static_cast<size_t>(st.st_size));
    size_t done = 0;
    while (done < data.size()) {
      const ssize_t n = ::read(fd, data.data() + done, data.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    data.resize(done);
  }
  ReadStream(fd, name, max_bytes, &data);
  return data;
}

// Closes `fd` (not standard input) when the scope ends, also on an exception.
struct InputCloser {
  int fd;
  ~InputCloser() {
    if (fd != STDIN_FILENO) ::close(fd);
  }
};

}  // namespace

std::string ReadFileToString(const std::string& path, size_t max_bytes) {
  const std::string name = path == "-" ? "standard input" : path;
  const InputCloser input{OpenInput(path, name)};
  return ReadOpenInput(input.fd, name, max_bytes);
}

FileText::FileText(FileText&& other) noexcept
    : mapped_(other.mapped_), size_(other.size_), text_(std::move(other.text_)) {
  other.mapped_ = nullptr;
  other.size_ = 0;
}

FileText& FileText::operator=(FileText&& other) noexcept {
  if (this != &other) {
    if (mapped_) ::munmap(const_cast<char*>(mapped_), size_);
    mapped_ = other.mapped_;
    size_ = other.size_;
    text_ = std::move(other.text_);
    other.mapped_ = nullptr;
    other.size_ = 0;
  }
  return *this;
}

FileText::~FileText() {
  if (mapped_) ::munmap(const_cast<char*>(mapped_), size_);
}

FileText ReadFileText(const std::string& path, size_t max_bytes) {
  const std::string name = path == "-" ? "standard input" : path;
  const InputCloser input{OpenInput(path, name)};
  FileText out;
  struct stat st;
  if (::fstat(input.fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0 &&
      static_cast<size_t>(st.st_size) <= max_bytes) {
    void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ,
                     MAP_PRIVATE | MAP_POPULATE, input.fd, 0);
    if (p != MAP_FAILED) {
      ::madvise(p, static_cast<size_t>(st.st_size), MADV_SEQUENTIAL);
      out.mapped_ = static_cast<const char*>(p);
      out.size_ = static_cast<size_t>(st.st_size);
      return out;
    }
  }
  // Standard input, FIFOs, empty or special files, files beyond max_bytes (an error): read from
  // the same descriptor (a FIFO cannot be opened twice without losing what it carries).
  out.text_ = ReadOpenInput(input.fd, name, max_bytes);
  return out;
}

}  // namespace eocal
