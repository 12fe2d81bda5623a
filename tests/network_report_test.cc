// The site report (network_report.h): what it says of a site with a blunder and a mis-surveyed
// target (named as such, not as its readings' outliers), its map limited on a large site, and
// the names escaped.
#include "eocal/network_report.h"

#include <gtest/gtest.h>

#include <string>

#include "test_support.h"

namespace eocal {
namespace {

using eocal_test::CountOf;

TEST(NetworkReport, NamesTheVerdictTheTrackersAndTheFlags) {
  SiteSimulationOptions sim;
  sim.num_targets = 30;
  sim.seed = 12;
  SimulatedSite site = SimulateSite(sim);
  site.network.trackers[0].name = "T<1>&";
  site.network.targets[1].surveyed_in_site.z() += 0.3;  // 15 sigma of its survey
  int blunder = -1;
  for (size_t i = 0; i < site.network.observations.size() && blunder < 0; ++i)
    if (!site.network.targets[site.network.observations[i].target].known)
      blunder = static_cast<int>(i);
  site.network.observations[blunder].gimbal_el_deg += 0.03;
  NetworkOptions options;
  options.loss = LossType::kCauchy;
  const NetworkResult r = AdjustNetwork(site.network, options);
  ASSERT_EQ(r.num_outliers, 1);
  ASSERT_TRUE(r.targets[1].mis_surveyed);
  const std::string html = RenderNetworkReport(site.network, r);
  EXPECT_NE(html.find("<b style=\"font-size:1.2em\">Usable</b>"), std::string::npos);
  for (size_t k = 1; k < site.network.trackers.size(); ++k) {
    const std::string& name = site.network.trackers[k].name;
    EXPECT_NE(html.find("<td class=\"l\">" + name + "</td>"), std::string::npos) << name;
  }
  const std::string& blundered = site.network.targets[site.network.observations[blunder].target].id;
  EXPECT_NE(html.find("<td class=\"l\">" + blundered + "</td>"), std::string::npos);
  EXPECT_NE(html.find("Target " + site.network.targets[1].id + " is not where its survey says"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">T&lt;1&gt;&amp;</td>"), std::string::npos);
  EXPECT_EQ(html.find("T<1>"), std::string::npos);
  EXPECT_EQ(CountOf(html, "<ellipse"), 30);
  EXPECT_EQ(CountOf(html, "Residuals</h2>"), 1);
  EXPECT_EQ(CountOf(html, ": azimuth residual"), 3);
}

TEST(NetworkReport, ALargeSitesMapDrawsALimitedSample) {
  SiteSimulationOptions sim;
  sim.num_targets = 2000;
  sim.known_fraction = 0.1;
  const SimulatedSite site = SimulateSite(sim);
  const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
  NetworkReportOptions options;
  options.max_map_targets = 500;
  const std::string html = RenderNetworkReport(site.network, r, options);
  const int ellipses = CountOf(html, "<ellipse");
  EXPECT_LE(ellipses, 500);
  EXPECT_GE(ellipses, 450);
  EXPECT_NE(html.find(std::to_string(ellipses) + " of 2000 targets drawn"), std::string::npos);
  EXPECT_LT(html.size(), 3000000u);  // the residual plots draw at most 2000 points each
}

}  // namespace
}  // namespace eocal
