#include "eocal/error.h"

namespace eocal {
namespace {

std::string Format(const SourceLocation& where, const std::string& message,
                   const std::string& hint) {
  std::string out;
  if (!where.file.empty()) {
    out += where.file;
    if (where.line > 0) out += ":" + std::to_string(where.line);
    if (where.column > 0) out += ":" + std::to_string(where.column);
    out += ": ";
  }
  out += message;
  if (!hint.empty()) out += "\n  hint: " + hint;
  return out;
}

}  // namespace

Error::Error(const std::string& message, const std::string& hint)
    : Error(SourceLocation{}, message, hint) {}

Error::Error(const SourceLocation& where, const std::string& message, const std::string& hint)
    : std::runtime_error(Format(where, message, hint)),
      where_(where),
      message_(message),
      hint_(hint) {}

}  // namespace eocal
