#include "eocal/read_observations.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>
#include <utility>

#include "eocal/csv_reader.h"
#include "eocal/error.h"
#include "eocal/tpoint.h"
#include "io/file_text.h"

namespace eocal {
namespace {

std::string SourceName(const std::string& path) { return path == "-" ? "standard input" : path; }

// `exclude` with TPOINT's star numbers ("39" or "[0039]") that are no observation's id replaced by
// the id of the star with that number.
std::vector<std::string> StarNumbersAsIds(const std::vector<std::string>& exclude,
                                          const TpointData& data) {
  std::vector<std::string> out;
  for (const std::string& entry : exclude) {
    std::string digits = entry;
    if (digits.size() > 2 && digits.front() == '[' && digits.back() == ']')
      digits = digits.substr(1, digits.size() - 2);
    const bool number =
        !digits.empty() && digits.size() < 8 &&
        std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); });
    bool is_id = false;
    for (int i = 0; i < data.observations.size() && !is_id; ++i)
      is_id = data.observations.id(i) == entry;
    std::string id = entry;
    if (number && !is_id)
      for (size_t i = 0; i < data.star_numbers.size(); ++i)
        if (data.star_numbers[i] == std::stoi(digits)) id = std::string(data.observations.id(i));
    out.push_back(id);
  }
  return out;
}

ObservationSet ParseTpoint(std::string_view text, const std::string& path,
                           const ReadObservationsOptions& options, ReadObservationsSummary* summary,
                           std::vector<std::string>* exclude) {
  if (options.convention != AzimuthConvention::kNorthClockwise)
    throw Error(SourceName(path) + " is a TPOINT file, read in the north_cw convention",
                "drop the x_ccw azimuth convention (--azimuth)");
  if (options.station || options.refraction_k != 0.0)
    throw Error(std::string(options.station ? "the station (--station)" : "--refraction_k") +
                    " has no effect on " + SourceName(path) +
                    ", a TPOINT file of star positions (not WGS84 references)",
                "drop it");
  TpointReadOptions read;
  read.south_zero_azimuth = options.tpoint_south_zero;
  TpointData data = ParseTpointIndat(text, SourceName(path), read);
  summary->tpoint_caption = data.caption;
  *exclude = StarNumbersAsIds(options.exclude, data);
  return std::move(data.observations);
}

ObservationSet ParseCsv(std::string_view text, const std::string& path,
                        const ReadObservationsOptions& options, ReadObservationsSummary* summary) {
  if (options.tpoint_south_zero)
    throw Error("the TPOINT south-zero azimuth option is for TPOINT input, but " +
                    SourceName(path) + " is read as an observations CSV",
                "drop the option (--tpoint_south_zero), or give the tpoint format");
  CsvReadOptions read;
  read.convention = options.convention;
  read.station = options.station;
  read.refraction_k = options.refraction_k;
  read.num_threads = options.num_threads;
  read.progress = options.progress;
  // A TPOINT file read as CSV (--format=csv) fails on its header: the hint says what it is.
  if (options.format != ObservationFormat::kCsv || !LooksLikeTpoint(text.substr(0, 1 << 16)))
    return ParseObservationsCsv(text, SourceName(path), read, &summary->csv);
  try {
    return ParseObservationsCsv(text, SourceName(path), read, &summary->csv);
  } catch (const Error& e) {
    throw Error(e.where(), e.message(),
                "the file looks like a TPOINT INDAT file: read it with --format=tpoint (or auto)");
  }
}

}  // namespace

ObservationSet ReadObservations(const std::string& path, const ReadObservationsOptions& options,
                                ReadObservationsSummary* summary) {
  ReadObservationsSummary local;
  if (summary == nullptr) summary = &local;
  CheckLengthUnit(options.length_unit);
  const FileText file = ReadFileText(path, options.max_bytes);
  const std::string_view text = file.view();
  const bool tpoint =
      options.format == ObservationFormat::kTpoint ||
      (options.format == ObservationFormat::kAuto && LooksLikeTpoint(text.substr(0, 1 << 16)));
  summary->format = tpoint ? ObservationFormat::kTpoint : ObservationFormat::kCsv;
  std::vector<std::string> exclude = options.exclude;
  ObservationSet set = tpoint ? ParseTpoint(text, path, options, summary, &exclude)
                              : ParseCsv(text, path, options, summary);
  summary->masking = true;
  MaskObservationsById(exclude, &set);
  summary->masking = false;
  set.length_unit = options.length_unit;
  return set;
}

void CheckLengthUnit(const std::string& unit) {
  const bool letters =
      !unit.empty() && unit.size() <= 16 &&
      std::all_of(unit.begin(), unit.end(), [](unsigned char c) { return std::isalpha(c); });
  if (!letters)
    throw Error("invalid length unit '" + unit + "'",
                "name the survey's length unit with 1-16 letters (m, km, ft, mm): it only labels "
                "the lengths, which are used as read");
}

void MaskObservationsById(const std::vector<std::string>& ids, ObservationSet* set) {
  if (!ids.empty() && !set->HasIds())
    throw Error(set->source_name + " has no ids (no id column): the ids to exclude ('" +
                    ids.front() + "', ...) name no observation",
                "add an id column to the CSV, or mask observations with weight 0");
  for (const std::string& id : ids) {
    bool found = false;
    for (int i = 0; i < set->size(); ++i) {
      if (set->id(i) != id) continue;
      set->observations[i].weight = 0.0;  // masked: the set stays valid
      found = true;
    }
    if (!found)
      throw Error("no observation has the id '" + id + "' in " + set->source_name,
                  "give ids of the observations file (its id column, e.g. '" +
                      std::string(set->id(0)) +
                      "'; of a TPOINT file also its star numbers, [0044] or 44)");
  }
}

}  // namespace eocal
