// The batch's summary (CSV, JSON) and its drift report (batch.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batch/batch_internal.h"
#include "eocal/batch.h"
#include "eocal/error.h"
#include "io/csv_lexer.h"
#include "report/svg_plot.h"

namespace eocal {
namespace internal {

double DaysOfLabel(const std::string& label) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, consumed = 0;
  double sec = 0.0;
  const char* s = label.c_str();
  auto fail = [&]() -> double {
    throw Error("label '" + label + "' is not an ISO 8601 date or time",
                "write e.g. 2026-12-13, 2026-12-13T21:05 or 2026-12-13T21:05:30Z");
  };
  if (std::sscanf(s, "%4d-%2d-%2d%n", &y, &mo, &d, &consumed) != 3 || consumed != 10) fail();
  // A day the month has (29 February in leap years only).
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  const int month_days[] = {31, leap ? 29 : 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (mo < 1 || mo > 12 || d < 1 || d > month_days[mo - 1]) fail();
  size_t at = 10;
  double offset_minutes = 0.0;
  if (at < label.size()) {
    if (label[at] != 'T' && label[at] != ' ') fail();
    if (std::sscanf(s + at + 1, "%2d:%2d%n", &h, &mi, &consumed) != 2 || consumed != 5) fail();
    at += 6;
    if (at < label.size() && label[at] == ':') {
      char* end = nullptr;
      sec = std::strtod(s + at + 1, &end);
      if (end == s + at + 1) fail();
      at = static_cast<size_t>(end - s);
    }
    if (at < label.size() && label[at] == 'Z') {
      ++at;
    } else if (at < label.size() && (label[at] == '+' || label[at] == '-')) {
      int oh = 0, om = 0;
      if (std::sscanf(s + at + 1, "%2d:%2d%n", &oh, &om, &consumed) != 2 || consumed != 5) fail();
      if (oh > 23 || om > 59) fail();  // UTC offsets are within +-23:59 (real ones +-14:00)
      offset_minutes = (label[at] == '+' ? 1 : -1) * (oh * 60.0 + om);
      at += 6;
    }
    if (at != label.size() || h > 23 || mi > 59 || sec < 0 || sec >= 61) fail();
  }
  // Days from the civil date (H. Hinnant's algorithm), then the time of day.
  const int yy = y - (mo <= 2);
  const int era = (yy >= 0 ? yy : yy - 399) / 400;
  const int yoe = yy - era * 400;
  const int doy = (153 * (mo + (mo > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const double days = era * 146097.0 + doe - 719468.0;
  return days + (h * 3600.0 + mi * 60.0 + sec - offset_minutes * 60.0) / 86400.0;
}

}  // namespace internal

namespace {

std::string Number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

std::string SigmaText(const ParameterSigma& s) { return s.value ? Number(*s.value) : ""; }

// "roll_deg" for the value and "sigma_roll_deg" for the sigma; "tx" and "sigma_tx".
std::string ParameterColumn(int k) { return InfoOfParameter(k).json_key; }
std::string TermColumn(int t) { return std::string(TermName(t)) + "_" + InfoOfTerm(t).json_key; }

}  // namespace

std::vector<int> internal::TermsOfRows(const std::vector<const BatchRow*>& rows) {
  std::vector<int> terms;
  for (int t = 0; t < kNumTerms; ++t) terms.push_back(t);
  for (const BatchRow* r : rows)
    for (const TermEstimate& e : r->terms)
      if (std::find(terms.begin(), terms.end(), e.term) == terms.end()) terms.push_back(e.term);
  return terms;
}

void StreamBatchSummaryCsv(const BatchSummary& summary,
                           const std::function<void(std::string_view)>& sink) {
  std::string out =
      "name,label,status,observations,output,method,num_observations,num_outliers,converged,"
      "usable,sky_rms_arcsec,seconds";
  for (int k = 0; k < kNumParameters; ++k)
    out += "," + ParameterColumn(k) + ",sigma_" + ParameterColumn(k);
  std::vector<const BatchRow*> rows;
  for (const BatchRow& r : summary.rows) rows.push_back(&r);
  const std::vector<int> term_columns = internal::TermsOfRows(rows);
  for (int t : term_columns) out += "," + TermColumn(t) + ",sigma_" + TermColumn(t);
  out += ",error\n";
  sink(out);
  for (const BatchRow& r : summary.rows) {
    out.clear();
    const bool ok = r.status != BatchStatus::kFailed;
    out += internal::QuoteTextCell(r.name) + "," + internal::QuoteTextCell(r.label) + "," +
           BatchStatusName(r.status) + "," + internal::QuoteTextCell(r.observations_path) + "," +
           internal::QuoteTextCell(r.output_path) + "," + r.method + ",";
    if (ok) {
      out += std::to_string(r.num_observations) + "," + std::to_string(r.num_outliers) + "," +
             (r.converged ? "true" : "false") + "," + (r.usable ? "true" : "false") + "," +
             Number(r.sky_rms_arcsec);
    } else {
      out += ",,,,";
    }
    out += "," + Number(r.seconds);
    for (int k = 0; k < kNumParameters; ++k)
      out += ok ? "," + Number(r.parameters[k]) + "," + SigmaText(r.sigma[k]) : ",,";
    for (int t : term_columns) {
      const TermEstimate* e = FindTermEstimate(r.terms, t);
      out += e ? "," + Number(e->value) + "," + SigmaText(e->sigma) : ",,";
    }
    out += "," + internal::QuoteTextCell(r.error) + "\n";
    sink(out);
  }
}

std::string FormatBatchSummaryCsv(const BatchSummary& summary) {
  std::string out;
  StreamBatchSummaryCsv(summary, [&](std::string_view piece) { out.append(piece); });
  return out;
}

namespace {

nlohmann::json RowJson(const BatchRow& r) {
  using nlohmann::json;
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  auto sigma = [&](const ParameterSigma& s) { return s.value ? number(*s.value) : json(nullptr); };
  json j = {{"name", r.name},
            {"label", r.label},
            {"status", BatchStatusName(r.status)},
            {"observations", r.observations_path},
            {"output", r.output_path},
            {"method", r.method},
            {"seconds", r.seconds}};
  if (r.status == BatchStatus::kFailed) {
    j["error"] = r.error;
    return j;
  }
  j["num_observations"] = r.num_observations;
  j["num_outliers"] = r.num_outliers;
  j["converged"] = r.converged;
  j["usable"] = r.usable;
  j["sky_rms_arcsec"] = number(r.sky_rms_arcsec);
  json p = json::object(), s = json::object(), terms = json::array();
  for (int k = 0; k < kNumParameters; ++k) {
    p[ParameterColumn(k)] = number(r.parameters[k]);
    s[ParameterColumn(k)] = sigma(r.sigma[k]);
  }
  for (const TermEstimate& e : r.terms)
    terms.push_back({{"name", e.name()},
                     {std::string("value_") + InfoOfTerm(e.term).json_key, number(e.value)},
                     {std::string("sigma_") + InfoOfTerm(e.term).json_key, sigma(e.sigma)}});
  j["parameters"] = p;
  j["sigma"] = s;
  j["terms"] = terms;
  return j;
}

}  // namespace

void StreamBatchSummaryJson(const BatchSummary& summary,
                            const std::function<void(std::string_view)>& sink) {
  // One row at a time (no document of every survey in memory), indented as dump(2) would.
  const nlohmann::json counts = {{"num_calibrated", summary.num_calibrated},
                                 {"num_up_to_date", summary.num_up_to_date},
                                 {"num_failed", summary.num_failed},
                                 {"seconds", summary.seconds}};
  std::string head = counts.dump(2);
  head.pop_back();  // the closing brace
  while (!head.empty() && (head.back() == '\n' || head.back() == ' ')) head.pop_back();
  sink(head + ",\n  \"surveys\": [");
  std::string piece;
  for (size_t i = 0; i < summary.rows.size(); ++i) {
    std::string row = RowJson(summary.rows[i]).dump(2);
    piece = i == 0 ? "\n    " : ",\n    ";
    for (char c : row) {
      piece += c;
      if (c == '\n') piece += "    ";
    }
    sink(piece);
  }
  sink(summary.rows.empty() ? "]\n}\n" : "\n  ]\n}\n");
}

std::string FormatBatchSummaryJson(const BatchSummary& summary) {
  std::string out;
  StreamBatchSummaryJson(summary, [&](std::string_view piece) { out.append(piece); });
  return out;
}

}  // namespace eocal
