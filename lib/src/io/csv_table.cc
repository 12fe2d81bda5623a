#include "io/csv_table.h"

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

void ContentLines::CheckLineEnds(std::string_view line, int line_no) const {
  const size_t cr = line.find('\r');
  if (cr != std::string_view::npos && cr + 1 < line.size())
    lexer_.Fail(line_no, static_cast<int>(cr) + 1,
                "a carriage return inside the line: the file's lines end in CR alone (classic "
                "Mac OS line ends), which read as one line",
                "convert the line ends to LF or CRLF, e.g. tr '\\r' '\\n' < in.csv > out.csv");
}

bool ContentLines::Next(std::string_view* line, int* line_no) {
  while (lines_.Next(line, line_no)) {
    if (line->size() > max_line_bytes_) {
      CheckLineEnds(*line, *line_no);
      lexer_.Fail(
          *line_no, static_cast<int>(max_line_bytes_) + 1,
          "line is longer than " + std::to_string(max_line_bytes_) + " bytes: this is not " + what_,
          "check that the file is the right input");
    }
    lexer_.CheckBytes(*line, *line_no);
    const std::string_view trimmed = Trim(*line);
    if (trimmed.empty() || IsCommentStart(trimmed[0])) {
      CheckLineEnds(*line, *line_no);
      continue;
    }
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
  lines->CheckLineEnds(text, line_no);
  lexer->Split(text, line_no, fields);
  header.line = line_no;
  // One column, with semicolons or tabs in it: values separated by another character.
  const size_t other = text.find_first_of(";\t");
  if (fields->size() == 1 && other != std::string_view::npos)
    lexer->Fail(line_no, static_cast<int>(other) + 1,
                std::string("the header is one column with ") +
                    (text[other] == ';' ? "semicolons" : "tabs") +
                    " in it: the values are separated by another character than the comma",
                "eocal reads comma-separated values with a '.' decimal point: export the file "
                "as CSV with commas");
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
