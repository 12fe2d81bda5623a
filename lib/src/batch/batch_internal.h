// Internal: helpers shared by the batch's manifest, run and outputs.
#ifndef EOCAL_SRC_BATCH_INTERNAL_H_
#define EOCAL_SRC_BATCH_INTERNAL_H_

#include <string>
#include <vector>

#include "eocal/batch.h"

namespace eocal {
namespace internal {

// The terms of a batch's columns and plots: CA NPAE TF TX RC RS, then every first-order term a
// row fitted, in the order first met (a harmonic fitted by one survey has its columns, empty in
// the others).
std::vector<int> TermsOfRows(const std::vector<const BatchRow*>& rows);

// Throws eocal::Error unless `name` can name output files: letters, digits, '.', '_', '-', '+',
// not starting with '.'.
void CheckBatchName(const std::string& name);
// The label (ISO 8601: YYYY-MM-DD, optionally followed by T or a space, hh:mm[:ss[.fff]] and Z or
// +hh:mm / -hh:mm) as days since 1970-01-01 UTC. Throws eocal::Error otherwise.
double DaysOfLabel(const std::string& label);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_BATCH_INTERNAL_H_
