// User-facing errors: what went wrong, where, and how to fix it.
//
// eocal throws eocal::Error for invalid user data (files, flags, degenerate surveys). CHECK-style
// assertions are reserved for programmer errors.
#ifndef EOCAL_ERROR_H_
#define EOCAL_ERROR_H_

#include <stdexcept>
#include <string>

namespace eocal {

// Where in a text file an error was found. line and column are 1-based; 0 means unknown.
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;
};

class Error : public std::runtime_error {
 public:
  // `message` says what is wrong; `hint` says how to fix it (may be empty).
  Error(const std::string& message, const std::string& hint = "");
  Error(const SourceLocation& where, const std::string& message, const std::string& hint = "");

  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }
  const std::string& hint() const { return hint_; }

 private:
  SourceLocation where_;
  std::string message_;
  std::string hint_;
};

}  // namespace eocal

#endif  // EOCAL_ERROR_H_
