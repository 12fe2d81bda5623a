#include "csv_table.h"

#include <cstring>
#include <unordered_map>

namespace eocal {
namespace internal {

std::string_view StripBom(std::string_view text) {
  if (text.size() >= 3 && std::memcmp(text.data(), "\xEF\xBB\xBF", 3) == 0) text.remove_prefix(3);
  return text;
}

ContentLines::ContentLines(std::string_view text, const CsvLexer& lexer, size_t max_line_bytes,
                           std::string_view comment_chars, const char* what, int lines_before)
    : lines_(text, lines_before),
      lexer_(lexer),
      max_line_bytes_(max_line_bytes),
      comment_chars_(comment_chars),
      what_(what) {}

bool ContentLines::Next(std::string_view* line, int* line_no) {
  while (lines_.Next(line, line_no)) {
    if (line->size() > max_line_bytes_)
      lexer_.Fail(
          *line_no, static_cast<int>(max_line_bytes_) + 1,
          "line is longer than " + std::to_string(max_line_bytes_) + " bytes: this is not " + what_,
          "check that the file is the right input");
    lexer_.CheckBytes(*line, *line_no);
    const std::string_view trimmed = Trim(*line);
    if (trimmed.empty() || IsCommentStart(trimmed[0])) continue;
    return true;
  }
  return false;
}

int CsvHeader::Find(std::string_view name) const {
  for (int k = 0; k < size(); ++k)
    if (names[k] == name) return k;
  return -1;
}

void CsvHeader::Require(std::initializer_list<const char*> columns, const CsvLexer& lexer,
                        const std::string& hint) const {
  for (const char* c : columns)
    if (!Has(c)) lexer.Fail(line, 1, std::string("missing required column '") + c + "'", hint);
}

void CsvHeader::CheckFieldCount(const std::vector<Field>& fields, std::string_view row, int line_no,
                                const CsvLexer& lexer, const char* hint) const {
  if (static_cast<int>(fields.size()) == size()) return;
  const int col = static_cast<int>(fields.size()) > size() ? fields[size()].column
                                                           : static_cast<int>(row.size()) + 1;
  lexer.Fail(line_no, col,
             "expected " + std::to_string(size()) + " fields (as in the header on line " +
                 std::to_string(line) + "), found " + std::to_string(fields.size()),
             hint);
}

CsvHeader ReadCsvHeader(ContentLines* lines, CsvLexer* lexer, std::vector<Field>* fields,
                        const std::string& empty_hint) {
  CsvHeader header;
  std::string_view text;
  int line_no = 0;
  if (!lines->Next(&text, &line_no))
    lexer->Fail(std::max(1, lines->line_no()), 1, "empty file: no header line", empty_hint);
  lexer->Split(text, line_no, fields);
  header.line = line_no;
  std::unordered_map<std::string, int> seen;
  for (size_t k = 0; k < fields->size(); ++k) {
    const Field& f = (*fields)[k];
    const std::string name(f.text);
    if (name.empty())
      lexer->Fail(line_no, f.column, "empty column name in the header",
                  "every column needs a name, e.g. gimbal_az_deg");
    if (!seen.emplace(name, static_cast<int>(k)).second)
      lexer->Fail(line_no, f.column,
                  "duplicated column '" + Printable(name) + "' (also column " +
                      std::to_string(seen[name] + 1) + ")",
                  "each column may appear once");
    header.names.push_back(name);
  }
  return header;
}

}  // namespace internal
}  // namespace eocal
