// The batch manifest and the other ways of listing surveys (batch.h).
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "batch/batch_internal.h"
#include "eocal/batch.h"
#include "eocal/calibrate_options.h"
#include "eocal/calibration_json.h"
#include "eocal/csv_reader.h"
#include "eocal/error.h"
#include "eocal/geodetic.h"
#include "io/csv_lexer.h"
#include "io/csv_table.h"
#include "io/file_text.h"

namespace eocal {
namespace {

using internal::Field;

// A cell's value applied to a survey; throws eocal::Error (message and hint, no location).
using CellSetter = std::function<void(const std::string& value, BatchSurvey* survey)>;

double NumberOf(const std::string& value, const char* column) {
  double v = 0.0;
  if (!internal::ParseDecimal(value, &v))
    throw Error(std::string("'") + value + "' is not a finite number for " + column,
                "write a decimal number, e.g. 5 or 0.5");
  return v;
}

bool BoolOf(const std::string& value, const char* column) {
  if (value == "true" || value == "1") return true;
  if (value == "false" || value == "0") return false;
  throw Error(std::string("'") + value + "' is not a boolean for " + column, "write true or false");
}

std::vector<std::string> ListOf(const std::string& value) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= value.size()) {
    size_t comma = value.find(',', start);
    if (comma == std::string::npos) comma = value.size();
    const std::string item(internal::Trim(std::string_view(value).substr(start, comma - start)));
    if (!item.empty()) out.push_back(item);
    start = comma + 1;
  }
  return out;
}

// The columns of the reading options a manifest may have (the CLI flags of the same names); the
// calibration's are the option table's (calibrate_options.h), besides observations, name and label.
const std::map<std::string, CellSetter>& Setters() {
  static const std::map<std::string, CellSetter> setters = {
      {"format",
       [](const std::string& v, BatchSurvey* s) {
         if (!ParseObservationFormat(v, &s->read.format))
           throw Error("invalid format '" + v + "'", "use auto, csv or tpoint");
       }},
      {"azimuth",
       [](const std::string& v, BatchSurvey* s) {
         if (!ParseAzimuthConvention(v, &s->read.convention))
           throw Error("invalid azimuth '" + v + "'", "use north_cw or x_ccw");
       }},
      {"station", [](const std::string& v, BatchSurvey* s) { s->read.station = ParseStation(v); }},
      {"refraction_k", [](const std::string& v,
                          BatchSurvey* s) { s->read.refraction_k = NumberOf(v, "refraction_k"); }},
      {"tpoint_south_zero",
       [](const std::string& v, BatchSurvey* s) {
         s->read.tpoint_south_zero = BoolOf(v, "tpoint_south_zero");
       }},
      {"exclude", [](const std::string& v, BatchSurvey* s) { s->read.exclude = ListOf(v); }},
  };
  return setters;
}

// A column of the option table; threads is not one: a batch runs each survey on one thread, its
// --threads surveys in parallel.
bool IsOptionColumn(const std::string& name) {
  return name != "threads" && FindCalibrateOption(name) != nullptr;
}

std::string DirectoryOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash + 1);
}

class ManifestReader {
 public:
  ManifestReader(const std::string& path, const BatchSurvey& defaults)
      : path_(path), dir_(DirectoryOf(path)), defaults_(defaults), lexer_(path) {}

  std::vector<BatchSurvey> Read() { return Parse(ReadFileToString(path_)); }

  std::vector<BatchSurvey> Parse(const std::string& text) {
    internal::ContentLines lines(internal::StripBom(text), lexer_, 1 << 16, "#", "a manifest line");
    std::vector<Field> fields;
    header_ = internal::ReadCsvHeader(&lines, &lexer_, &fields,
                                      "the manifest needs a header line (observations,...) and "
                                      "one line per survey");
    CheckHeader();
    std::string_view line;
    int line_no = 0;
    std::vector<BatchSurvey> surveys;
    while (lines.Next(&line, &line_no)) {
      lexer_.Split(line, line_no, &fields);
      header_.CheckFieldCount(fields, line, line_no, lexer_,
                              "every line needs one value per header column (quote values "
                              "with commas: \"CA,NPAE\")");
      surveys.push_back(Row(fields, line_no));
    }
    if (surveys.empty()) lexer_.Fail(header_.line, 1, "no surveys after the header");
    return surveys;
  }

 private:
  void CheckHeader() const {
    header_.Require({"observations"}, lexer_, "the manifest lists the observation files");
    for (int c = 0; c < header_.size(); ++c) {
      const std::string& name = header_.names[c];
      if (name == "observations" || name == "name" || name == "label" || Setters().count(name) ||
          IsOptionColumn(name))
        continue;
      if (name == "threads")
        lexer_.Fail(header_.line, 1, "threads is not a manifest column",
                    "a batch calibrates each survey on one thread and --threads surveys in "
                    "parallel: give eocal batch --threads=N");
      std::string known = "observations, name, label";
      for (const auto& entry : Setters()) known += ", " + entry.first;
      for (const CalibrateOption& o : CalibrateOptionTable())
        if (IsOptionColumn(o.name)) known += ", " + o.name;
      lexer_.Fail(header_.line, 1, "unknown manifest column '" + name + "'",
                  "the columns are " + known);
    }
  }

  BatchSurvey Row(const std::vector<Field>& fields, int line_no) {
    BatchSurvey s = defaults_;
    s.manifest_line = line_no;
    std::vector<std::string> given;
    std::vector<int> given_columns;
    for (int c = 0; c < header_.size(); ++c) {
      const std::string value(internal::Trim(fields[c].text));
      const std::string& column = header_.names[c];
      if (value.empty()) {
        if (column == "observations")
          lexer_.Fail(line_no, fields[c].column, "the observations path is empty",
                      "give the survey's observations file");
        continue;
      }
      try {
        Apply(column, value, &s);
      } catch (const Error& e) {
        lexer_.Fail(line_no, fields[c].column, "column " + column + ": " + e.message(), e.hint());
      }
      if (IsOptionColumn(column))
        given.push_back(column), given_columns.push_back(fields[c].column);
    }
    CheckOptionsTakeEffect(s, given, given_columns, line_no);
    if (!s.calibrate.initial_path.empty()) {
      try {
        ReadInitialCalibration(&s.calibrate);
      } catch (const Error& e) {
        lexer_.Fail(line_no, 1, std::string("column initial: ") + e.what(), e.hint());
      }
    }
    std::string error;
    if (!s.calibrate.refine.IsValid(&error)) lexer_.Fail(line_no, 1, error);
    if (s.name.empty()) s.name = BatchNameOfPath(s.observations_path);
    CheckUniqueName(s.name, line_no);
    return s;
  }

  // A cell that sets an option with no effect on its row (another method's, a robust loss's with
  // loss none, ...) is an error at the cell.
  void CheckOptionsTakeEffect(const BatchSurvey& s, const std::vector<std::string>& given,
                              const std::vector<int>& columns, int line_no) const {
    const std::optional<InertOption> inert = FindInertOption(s.calibrate, given);
    if (!inert) return;
    int column = 1;
    for (size_t k = 0; k < given.size(); ++k)
      if (given[k] == inert->name) column = columns[k];
    const std::string also = inert->and_because.empty()
                                 ? ""
                                 : " and " + inert->and_because + " " + inert->and_because_value;
    lexer_.Fail(line_no, column,
                "column " + inert->name + " has no effect with " + inert->because + " " +
                    inert->because_value + also + ": " + inert->reason,
                "empty the cell, or " + inert->hint.substr(inert->hint.find("drop it, or ") == 0
                                                               ? std::string("drop it, or ").size()
                                                               : 0));
  }

  void Apply(const std::string& column, const std::string& value, BatchSurvey* s) const {
    if (column == "observations") {
      s->observations_path = value.front() == '/' ? value : dir_ + value;
    } else if (column == "name") {
      internal::CheckBatchName(value);
      s->name = value;
    } else if (column == "label") {
      internal::DaysOfLabel(value);  // throws when not ISO 8601
      s->label = value;
    } else if (IsOptionColumn(column)) {
      // A calibration JSON of column initial is found beside the manifest, as the observations.
      const bool path = column == "initial" && value != "closed_form" && value != "paper";
      SetCalibrateOption(column, path && value.front() != '/' ? dir_ + value : value, column,
                         &s->calibrate);
    } else {
      Setters().at(column)(value, s);
    }
  }

  void CheckUniqueName(const std::string& name, int line_no) {
    const auto [it, inserted] = names_.emplace(name, line_no);
    if (!inserted)
      lexer_.Fail(line_no, 1,
                  "survey name '" + name + "' is also that of line " + std::to_string(it->second),
                  "give each survey its own name (name column): its outputs are NAME.json");
  }

  std::string path_, dir_;
  const BatchSurvey& defaults_;
  internal::CsvLexer lexer_;
  internal::CsvHeader header_;
  std::map<std::string, int> names_;
};

}  // namespace

std::vector<BatchSurvey> ParseBatchManifest(const std::string& text, const std::string& path,
                                            const BatchSurvey& defaults) {
  return ManifestReader(path, defaults).Parse(text);
}

std::vector<BatchSurvey> ReadBatchManifest(const std::string& path, const BatchSurvey& defaults) {
  return ManifestReader(path, defaults).Read();
}

std::vector<BatchSurvey> BatchSurveysOfFiles(const std::vector<std::string>& paths,
                                             const BatchSurvey& defaults) {
  std::vector<BatchSurvey> surveys;
  std::map<std::string, std::string> names;
  for (const std::string& path : paths) {
    BatchSurvey s = defaults;
    s.observations_path = path;
    s.name = BatchNameOfPath(path);
    const auto [it, inserted] = names.emplace(s.name, path);
    if (!inserted)
      throw Error("the observation files " + it->second + " and " + path + " have the same name '" +
                      s.name + "', and so the same output " + s.name + ".json",
                  "rename one, or list the surveys in a manifest with a name column");
    surveys.push_back(std::move(s));
  }
  return surveys;
}

std::vector<BatchSurvey> ShardOf(const std::vector<BatchSurvey>& surveys, int index, int count) {
  if (count < 1 || index < 0 || index >= count)
    throw Error(
        "shard " + std::to_string(index) + " of " + std::to_string(count) + " does not exist",
        "give an index from 0 to count - 1 (SLURM_ARRAY_TASK_ID with --array=0-" +
            std::to_string(count > 0 ? count - 1 : 0) + ")");
  std::vector<BatchSurvey> out;
  for (size_t i = static_cast<size_t>(index); i < surveys.size(); i += count)
    out.push_back(surveys[i]);
  return out;
}

}  // namespace eocal
