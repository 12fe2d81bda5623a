// Reading an input file whole, with the limits and errors of every eocal reader (internal).
#ifndef EOCAL_IO_FILE_TEXT_H_
#define EOCAL_IO_FILE_TEXT_H_

#include <cstddef>
#include <string>
#include <string_view>

#include "eocal/csv_reader.h"

namespace eocal {

// Reads a whole file into memory, once ("-" reads standard input; FIFOs and process substitutions
// work). Throws eocal::Error naming the file when it cannot be opened, is a directory, is larger
// than `max_bytes` (the message names --max_input_mb), or holds binary data (a NUL byte in a
// stream that has no size, e.g. /dev/zero).
std::string ReadFileToString(const std::string& path, size_t max_bytes = kDefaultMaxInputBytes);

// The text of a file as ReadFileToString() reads it, without a copy for a regular file: the file
// is mapped read-only (no buffer to allocate, zero and fill; the page cache is the memory).
// Streams (standard input, FIFOs) are read into memory. The same errors as ReadFileToString().
class FileText {
 public:
  FileText() = default;
  FileText(const FileText&) = delete;
  FileText& operator=(const FileText&) = delete;
  FileText(FileText&& other) noexcept;
  FileText& operator=(FileText&& other) noexcept;
  ~FileText();

  std::string_view view() const { return mapped_ ? std::string_view(mapped_, size_) : text_; }

 private:
  friend FileText ReadFileText(const std::string& path, size_t max_bytes);
  const char* mapped_ = nullptr;
  size_t size_ = 0;
  std::string text_;
};
FileText ReadFileText(const std::string& path, size_t max_bytes = kDefaultMaxInputBytes);

}  // namespace eocal

#endif  // EOCAL_IO_FILE_TEXT_H_
