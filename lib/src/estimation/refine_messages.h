// Internal: every message of the refinement (warnings and the reasons a sigma is missing), in one
// place, defined in refine_summary.cc beside BriefReport() and FullReport().
#ifndef EOCAL_SRC_REFINE_MESSAGES_H_
#define EOCAL_SRC_REFINE_MESSAGES_H_

#include <string>

namespace eocal {
namespace internal {

std::string HeldFixedReason();
std::string NotFittedReason();
std::string NoCovarianceReason();
std::string UndeterminedReason();
std::string DirectionsOnlyTranslationReason();
std::string SigmaBeyondBoundReason(double sigma, bool is_translation, double bound);

std::string DirectionsOnlyWarning();
std::string WeakCombinationWarning(double relative_singular_value);
std::string UndeterminedWarning(int num_residuals, int rank, int num_free);
std::string NoRedundancyWarning();
std::string CovarianceFailedWarning();
std::string TermNotSignificantWarning(const std::string& term, double t_statistic);
std::string TermCorrelationWarning(const std::string& a, const std::string& b, double correlation);
std::string ParameterCorrelationWarning(const std::string& a, const std::string& b,
                                        double correlation);
std::string StrongCorrelationsWarning(int num_pairs);
std::string OutliersKeptWarning(int num_flagged);
std::string OutlierSetChangingWarning();
std::string NonNormalResidualsWarning(int num_flagged, int num_observations);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_REFINE_MESSAGES_H_
