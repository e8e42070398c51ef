// One scan's inputs together: the grid waits for the objects / field of view of its own stamp, in any order.

#include <string>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/perception/objects.hpp"
#include "interaction_lane_grid/core/grid/scan_assembler.hpp"

namespace core = interaction_lane_grid::core;

namespace {

using Assembler = core::ScanAssembler<std::string, std::string, std::string>;  // grid; objects (0), fov (1)
constexpr std::size_t kObjects = 0, kFov = 1;
constexpr int64_t kMs = 1'000'000;

core::ScanAssemblerParams params(int64_t wait_ms = 100) {
  core::ScanAssemblerParams p;
  p.max_wait_ns = wait_ms * kMs;
  return p;
}

const core::ChosenInput<std::string>& obj(const Assembler::Scan& s) { return std::get<kObjects>(s.inputs); }
const core::ChosenInput<std::string>& fov(const Assembler::Scan& s) { return std::get<kFov>(s.inputs); }

}  // namespace

TEST(ScanAssembler, GridWaitsForItsObjectsWhenTheyComeLate) {
  Assembler a(params());
  a.add<kObjects>(100, "objects@100", 0);
  a.add<kFov>(200, "fov@200", 1 * kMs);
  // The grid of scan 200 arrives before that scan's objects: it must not take scan 100's.
  EXPECT_TRUE(a.addGrid(200, "grid@200", 2 * kMs).empty());
  EXPECT_EQ(a.pending(), 1u);
  const auto out = a.add<kObjects>(200, "objects@200", 30 * kMs);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].grid, "grid@200");
  ASSERT_TRUE(obj(out[0]).value.has_value());
  EXPECT_EQ(*obj(out[0]).value, "objects@200");
  EXPECT_TRUE(obj(out[0]).exact);
  EXPECT_TRUE(fov(out[0]).exact);
  EXPECT_EQ(out[0].waited_ns, 28 * kMs);
  EXPECT_EQ(a.pending(), 0u);
}

TEST(ScanAssembler, ObjectsFirstThenGridGoesOutAtOnce) {
  Assembler a(params());
  a.add<kObjects>(300, "objects@300", 0);
  a.add<kFov>(300, "fov@300", 0);
  const auto out = a.addGrid(300, "grid@300", 1 * kMs);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(obj(out[0]).exact);
  EXPECT_EQ(out[0].waited_ns, 0);
}

TEST(ScanAssembler, WaitExpiresWithTheNearestObjects) {
  Assembler a(params(100));
  a.add<kFov>(200, "fov@200", 0);
  a.add<kObjects>(100, "objects@100", 0);
  EXPECT_TRUE(a.addGrid(200, "grid@200", 0).empty());
  EXPECT_TRUE(a.expire(99 * kMs).empty());
  const auto out = a.expire(100 * kMs);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_TRUE(obj(out[0]).value.has_value());
  EXPECT_EQ(*obj(out[0]).value, "objects@100");
  EXPECT_FALSE(obj(out[0]).exact);
  EXPECT_EQ(obj(out[0]).stamp_ns, 100);
}

TEST(ScanAssembler, ALaterStampFromTheSourceMeansThisScansObjectsWereDropped) {
  Assembler a(params(1000));
  a.add<kFov>(200, "fov@200", 0);
  a.add<kObjects>(100, "objects@100", 0);
  EXPECT_TRUE(a.addGrid(200, "grid@200", 0).empty());
  // The objects nodelet skipped scan 200 and published scan 300: no reason to wait for the full timeout.
  const auto out = a.add<kObjects>(300, "objects@300", 5 * kMs);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].grid, "grid@200");
  EXPECT_FALSE(obj(out[0]).exact);
  // Equally near (100 before, 100 after): the one that already happened.
  EXPECT_EQ(*obj(out[0]).value, "objects@100");
}

TEST(ScanAssembler, NoWaitForInputsNobodyProduces) {
  Assembler a(params(1000));
  a.expect({false, false});
  const auto out = a.addGrid(200, "grid@200", 0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(obj(out[0]).value.has_value());
  EXPECT_FALSE(fov(out[0]).value.has_value());
}

TEST(ScanAssembler, GridsLeaveInStampOrderAndTheQueueIsBounded) {
  core::ScanAssemblerParams p = params(1000);
  p.max_pending = 2;
  Assembler a(p);
  a.expect({true, false});
  EXPECT_TRUE(a.addGrid(300, "grid@300", 0).empty());
  EXPECT_TRUE(a.addGrid(200, "grid@200", 0).empty());  // out of order: goes first
  // A third waiting grid flushes the oldest with what it has.
  auto out = a.addGrid(400, "grid@400", 0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].grid, "grid@200");
  EXPECT_FALSE(obj(out[0]).value.has_value());
  out = a.add<kObjects>(300, "objects@300", 1);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].grid, "grid@300");
  EXPECT_TRUE(obj(out[0]).exact);
  out = a.flush(2);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].grid, "grid@400");
  EXPECT_EQ(*obj(out[0]).value, "objects@300");
}

TEST(ScanAssembler, ClearForgetsTheOldTimeline) {
  Assembler a(params());
  a.add<kObjects>(500, "objects@500", 0);
  a.clear();
  a.expect({false, false});
  const auto out = a.addGrid(100, "grid@100", 0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(obj(out[0]).value.has_value());
}

TEST(ScanAssembler, RejectsBadParameters) {
  core::ScanAssemblerParams p;
  p.max_wait_ns = -1;
  EXPECT_THROW(Assembler{p}, core::InvalidArgument);
  p = {};
  p.max_pending = 0;
  EXPECT_THROW(Assembler{p}, core::InvalidArgument);
  p = {};
  p.history = 0;
  EXPECT_THROW(Assembler{p}, core::InvalidArgument);
}

TEST(PredictObjects, ConstantVelocityAndYawRate) {
  core::TrackedObject o;
  o.box.centre = core::Point2(10.0, 0.0);
  o.velocity = Eigen::Vector2d(5.0, 0.0);
  std::vector<core::TrackedObject> v{o};
  core::predictObjects(v, 0.1);
  EXPECT_NEAR(v[0].box.centre.x(), 10.5, 1e-12);
  EXPECT_NEAR(v[0].box.centre.y(), 0.0, 1e-12);
  v[0].yaw_rate = 1.0;
  core::predictObjects(v, -0.1);
  EXPECT_NEAR(v[0].box.centre.x(), 10.0, 1e-12);
  EXPECT_NEAR(v[0].box.yaw, -0.1, 1e-12);
  EXPECT_NEAR(v[0].velocity.norm(), 5.0, 1e-12);
  EXPECT_NEAR(std::atan2(v[0].velocity.y(), v[0].velocity.x()), -0.1, 1e-12);
}

TEST(ScanAssembler, ThreeInputsAStalledOneIsWaitedFor) {
  // grid; area of interest (0), objects (1), field of view (2)
  core::ScanAssembler<int, std::string, std::string, std::string> a(params(150));
  a.add<1>(200, "objects@200", 0);
  a.add<2>(200, "fov@200", 0);
  a.add<0>(100, "aoi@100", 0);
  EXPECT_TRUE(a.addGrid(200, 7, 1 * kMs).empty());
  // The AOI's source stalls for 120 ms: the grid still gets its own scan's AOI, not the one 100 ns older.
  EXPECT_TRUE(a.expire(100 * kMs).empty());
  const auto out = a.add<0>(200, "aoi@200", 121 * kMs);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].grid, 7);
  EXPECT_EQ(*std::get<0>(out[0].inputs).value, "aoi@200");
  EXPECT_TRUE(std::get<0>(out[0].inputs).exact);
  EXPECT_TRUE(std::get<1>(out[0].inputs).exact);
  EXPECT_TRUE(std::get<2>(out[0].inputs).exact);
  EXPECT_EQ(out[0].waited_ns, 120 * kMs);
}
