#include "eocal/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "eocal/error.h"

namespace eocal {

void WriteFileAtomically(const std::string& path, std::string_view contents) {
  if (path.empty()) throw Error("empty output path", "give a file name");
  std::string tmpl = path + ".tmp.XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = mkstemp(name.data());
  if (fd < 0) {
    throw Error(SourceLocation{path, 0, 0},
                std::string("cannot create the output file: ") + std::strerror(errno),
                "check that the directory exists and is writable");
  }
  const std::string tmp(name.data());
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw Error(
        SourceLocation{path, 0, 0}, std::string(what) + ": " + std::strerror(err),
        "check the free disk space and permissions; the previous file (if any) is untouched");
  };
  size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write the output file");
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) fail("cannot flush the output file");
  // mkstemp creates 0600; give the file the usual permissions (subject to the umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw Error(SourceLocation{path, 0, 0},
                std::string("cannot close the output file: ") + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw Error(SourceLocation{path, 0, 0},
                std::string("cannot rename the output file into place: ") + std::strerror(err),
                "is the output path a directory?");
  }
}

}  // namespace eocal
