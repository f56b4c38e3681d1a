// MUMPS's analysis kept between Ipopt's solves (nmpc/mumps_analysis.h): which calls reach MUMPS,
// on a recording stand-in, and how many analyses an NMPC flight makes through fms_nmpc's own
// binding of dmumps_c (this test links no other).
#include "nmpc/mumps_analysis.h"

#include <vector>

#include <gtest/gtest.h>

#include "nmpc/nmpc.h"

namespace fms::nmpc {
namespace {

std::vector<int> g_jobs;  // the jobs that reached the stand-in
int g_info = 0;           // INFO(1) the stand-in reports

void stand_in(DMUMPS_STRUC_C* id) {
  g_jobs.push_back(id->job);
  id->info[0] = g_info;
}

// A 3 x 3 symmetric pattern, as Ipopt hands it over (controls as Ipopt's options set them).
struct Instance {
  std::vector<MUMPS_INT> irn{1, 2, 3, 2}, jcn{1, 2, 3, 1};
  std::vector<double> a{4, 5, 6, 1};
  DMUMPS_STRUC_C id{};
  Instance() {
    id.sym = 2;
    id.par = 1;
    id.n = 3;
    id.nz = 4;
    id.irn = irn.data();
    id.jcn = jcn.data();
    id.a = a.data();
    id.icntl[6] = 0;    // AMD
    id.icntl[13] = 10;  // memory head-room
    id.cntl[0] = 1e-6;
  }
  void call(int job) {
    id.job = job;
    call_mumps(&id, stand_in);
  }
};

TEST(MumpsAnalysis, ARepeatOfTheLastAnalysisIsSkipped) {
  g_jobs.clear();
  g_info = 0;
  Instance m;
  const MumpsAnalyses before = mumps_analyses();
  m.call(-1);
  m.call(1);
  m.call(2);
  m.a[0] = 40.0;  // new values, same structure: factorised, not analysed again
  m.call(1);
  m.call(2);
  m.call(3);
  EXPECT_EQ(g_jobs, (std::vector<int>{-1, 1, 2, 2, 3}));
  EXPECT_EQ(m.id.info[0], 0);
  const MumpsAnalyses after = mumps_analyses();
  EXPECT_EQ(after.run - before.run, 1);
  EXPECT_EQ(after.reused - before.reused, 1);
}

TEST(MumpsAnalysis, AnotherStructureOrControlIsAnalysed) {
  g_jobs.clear();
  g_info = 0;
  Instance m;
  m.call(-1);
  m.call(1);
  m.jcn[3] = 3;  // another pattern
  m.call(1);
  m.call(1);
  m.id.icntl[13] = 20;  // another memory head-room
  m.call(1);
  m.id.cntl[0] = 1e-4;  // another pivot threshold
  m.call(1);
  EXPECT_EQ(g_jobs, (std::vector<int>{-1, 1, 1, 1, 1}));
}

TEST(MumpsAnalysis, AnAnalysisThatReadsTheValuesIsAlwaysMade) {
  g_jobs.clear();
  g_info = 0;
  Instance m;
  m.id.icntl[5] = 7;  // maximum-weight matching on the values
  m.call(1);
  m.call(1);
  m.id.icntl[5] = 0;
  m.id.icntl[7] = 77;  // scaling computed from the values
  m.call(1);
  m.call(1);
  EXPECT_EQ(g_jobs, (std::vector<int>{1, 1, 1, 1}));
}

TEST(MumpsAnalysis, AFailedAnalysisOrANewInstanceIsAnalysedAgain) {
  g_jobs.clear();
  Instance m;
  g_info = -5;  // MUMPS failed
  m.call(1);
  g_info = 0;
  m.call(1);
  m.call(-2);  // the instance ends; a new one may take its address
  m.call(-1);
  m.call(1);
  m.call(1);
  EXPECT_EQ(g_jobs, (std::vector<int>{1, 1, -2, -1, 1}));
}

// Through fms_nmpc's binding: Ipopt analyses the KKT matrix on the first solve only.
TEST(MumpsAnalysis, AnNmpcFlightAnalysesTheKktMatrixOnce) {
  NmpcConfig c;
  c.enforce_deadline = false;
  NmpcTracker t(c);
  model::State x = model::trim_hover(c.params)->x;
  x[model::kZ] = -10.0;
  std::vector<ReferencePoint> ref(static_cast<std::size_t>(c.horizon) + 1);
  const MumpsAnalyses before = mumps_analyses();
  for (int k = 0; k < 10; ++k) {
    for (std::size_t i = 0; i < ref.size(); ++i)
      ref[i] = {0.2 * static_cast<double>(k + static_cast<int>(i)), 0.0, -10.0, 0.0};
    const TrackerOutput out = t.step(x, ref, {});
    ASSERT_EQ(out.stats.status, SolveStatus::kSolved) << "solve " << k;
    x = out.predicted[1];
  }
  const MumpsAnalyses after = mumps_analyses();
  EXPECT_EQ(after.run - before.run, 1);
  EXPECT_EQ(after.reused - before.reused, 9);
}

}  // namespace
}  // namespace fms::nmpc
