// The public API of eocal in one include. Dependencies flow one way: angles and frames ->
// closed form -> refinement -> input/output (see README.md, "Layout").
#ifndef EOCAL_EOCAL_H_
#define EOCAL_EOCAL_H_

#include "eocal/angles.h"
#include "eocal/apply.h"
#include "eocal/axis_terms.h"
#include "eocal/batch.h"
#include "eocal/calibrate.h"
#include "eocal/calibration.h"
#include "eocal/calibration_json.h"
#include "eocal/calibration_record.h"
#include "eocal/closed_form.h"
#include "eocal/compare.h"
#include "eocal/cross_validation.h"
#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/design.h"
#include "eocal/error.h"
#include "eocal/geodetic.h"
#include "eocal/localization.h"
#include "eocal/observation_columns.h"
#include "eocal/observations.h"
#include "eocal/output_files.h"
#include "eocal/paper_flow.h"
#include "eocal/read_observations.h"
#include "eocal/parameters.h"
#include "eocal/refine.h"
#include "eocal/report.h"
#include "eocal/residuals.h"
#include "eocal/rotation.h"
#include "eocal/simulate.h"
#include "eocal/statistics.h"
#include "eocal/tpoint.h"
#include "eocal/types.h"
#include "eocal/version.h"

#endif  // EOCAL_EOCAL_H_
