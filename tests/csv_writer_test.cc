// The tests of eocal/csv_writer.h, checked against an expectation computed independently.
#include "eocal/csv_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "eocal/calibrate.h"
#include "eocal/compare.h"
#include "eocal/csv_reader.h"
#include "eocal/design.h"
#include "eocal/residuals.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {

TEST(CsvWriter, WrittenSurveysReadBackToTheSameObservations) {
  const Calibration truth = Calibration::FromParameters(
      {0.5, -0.3, 20.0}, Eigen::Vector3d(1.0, 2.0, -0.5), 0.1, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 30;
  ObservationSet set = Simulate(sim, truth).observations;
  set.ids.Set(0, "with,comma \"quoted\"");
  set.observations[1].weight = 2.5;
  set.observations[2].gimbal_range = std::nan("");
  const std::string path = eocal_test::TempDir() + "/w.csv";
  CsvWriteOptions write;
  write.comment = "written by the test";
  WriteObservationsCsv(path, set, write);
  const ObservationSet back = ReadObservationsCsv(path, CsvReadOptions());
  ASSERT_EQ(back.size(), set.size());
  for (int i = 0; i < set.size(); ++i) {
    const Observation &a = set.observations[i], &b = back.observations[i];
    EXPECT_EQ(set.id(i), back.id(i));
    EXPECT_NEAR(a.gimbal_az_deg, b.gimbal_az_deg, 1e-9);
    EXPECT_NEAR(a.gimbal_el_deg, b.gimbal_el_deg, 1e-9);
    EXPECT_EQ(a.has_gimbal_range(), b.has_gimbal_range());
    if (a.has_gimbal_range()) {
      EXPECT_NEAR(a.gimbal_range, b.gimbal_range, 1e-6);
    }
    EXPECT_LT((a.target_in_local - b.target_in_local).norm(), 1e-5);
    EXPECT_DOUBLE_EQ(a.weight, b.weight);
  }
}

}  // namespace eocal
