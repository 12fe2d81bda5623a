// The accuracy study's section on reference targets surveyed with an error (survey_error_study.cc).
#ifndef EOCAL_BENCHMARKS_SURVEY_ERROR_STUDY_H_
#define EOCAL_BENCHMARKS_SURVEY_ERROR_STUDY_H_

#include <string>

// Runs `trials` surveys (at least 300 for the criteria) and returns the Markdown section.
std::string SurveyErrorSection(int trials);
// The network's section: `trials` simulated 3-tracker sites against their Cramér-Rao bound.
std::string NetworkSection(int trials);
// The network with every tracker's CA, NPAE and RC: `trials` sites against their Cramér-Rao
// bound.
std::string NetworkTermsSection(int trials);
// The network's outlier verdict: `trials` sites per row with 3% blunders, found and false.
std::string VerdictSection(int trials);
// One tracker's targets seen 5 times: `trials` surveys fitted with a targets file (shared
// positions) and with per-reading sigmas, against their Cramér-Rao bound.
std::string SharedTargetsSection(int trials);
// The five sections above, in the study's order.
std::string SurveyedTargetsSections(int trials);

#endif  // EOCAL_BENCHMARKS_SURVEY_ERROR_STUDY_H_
