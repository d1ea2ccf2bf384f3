// The main() of every GoogleTest binary here: GoogleTest's own, except that a run that selected no
// test fails. GoogleTest 1.12 exits 0 when --gtest_filter matches nothing, so a ctest row that
// names its tests by hand would stay green after a test it names was renamed or removed.
#include <gtest/gtest.h>

#include <cstdio>

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  if (!GTEST_FLAG_GET(list_tests) && testing::UnitTest::GetInstance()->test_to_run_count() == 0) {
    std::fprintf(stderr, "error: no test selected (--gtest_filter=%s): a run that runs no test fails\n",
                 GTEST_FLAG_GET(filter).c_str());
    return 1;
  }
  return rc;
}
