// The whole detector with its vector code and with the scalar reference on the same frames (two
// renderers, 8, 12 and 16 bits: detector_frames.hpp), and both against the figures the detector
// gave before it had vector code (golden/, written by the scalar detector of the commit before,
// on the same frames).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "detector_frames.hpp"

namespace vt = rrr::vision::testing;

namespace {

// Token by token: words and counts equal, every other number within tol.
void expect_same_figures(const std::string& got, const std::string& want, double tol, const std::string& what) {
  std::istringstream g(got), w(want);
  std::string a, b;
  int n = 0;
  while (w >> b) {
    ASSERT_TRUE(static_cast<bool>(g >> a)) << what << ": ends after " << n << " figures";
    ++n;
    char* end = nullptr;
    const double x = std::strtod(b.c_str(), &end);
    if (*end != '\0') {
      ASSERT_EQ(a, b) << what;
      continue;
    }
    ASSERT_NEAR(std::strtod(a.c_str(), nullptr), x, tol) << what << ", figure " << n;
  }
  EXPECT_FALSE(static_cast<bool>(g >> a)) << what << ": more figures than expected";
  EXPECT_GT(n, 0) << what;
}

const std::vector<vt::DetectorCase>& cases() {
  static const std::vector<vt::DetectorCase> c = vt::detector_cases();
  return c;
}

}  // namespace

// The same frames through the vector and the scalar detector: the same detections, centroids
// and every other figure within 1e-9.
TEST(ScanKernels, TheDetectorGivesTheSameFiguresWithVectorAndScalarCode) {
  for (size_t i = 0; i < cases().size(); ++i)
    expect_same_figures(vt::detector_figures(cases()[i], true), vt::detector_figures(cases()[i], false), 1e-9,
                        "frame " + std::to_string(i));
}

#if defined(__x86_64__)
// Before the vector code (written by the scalar detector of the commit before it): the same
// figures, centroids within 1e-9 px, from both versions. x86-64 only: the frames' noise comes from
// the C++ library's random distributions, and another architecture's compiler may fuse the
// scalar code's multiply-adds.
TEST(ScanKernels, TheDetectorGivesTheFiguresItGaveBeforeItsVectorCode) {
  std::ifstream in(RRR_DETECTOR_GOLDEN);
  ASSERT_TRUE(in.good()) << RRR_DETECTOR_GOLDEN;
  std::stringstream want;
  want << in.rdbuf();
  std::string vector_figures, scalar_figures;
  for (const vt::DetectorCase& c : cases()) {
    vector_figures += vt::detector_figures(c, true);
    scalar_figures += vt::detector_figures(c, false);
  }
  expect_same_figures(vector_figures, want.str(), 1e-9, "vector code against the golden file");
  expect_same_figures(scalar_figures, want.str(), 1e-9, "scalar code against the golden file");
}
#endif
