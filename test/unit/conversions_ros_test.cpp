// Round trips through every message converter of src/ros/*_conversions.cpp: core -> message -> core gives back
// every field the message carries (exactly, or to the message's float32 precision), on values the real code makes
// (the case-study maps, their AOI, a characterized grid) and on hand-set values that exercise every field.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/grid/earliest_arrival.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"
#include "interaction_lane_grid/ros/lane_map_conversions.hpp"
#include "interaction_lane_grid/ros/message_checks.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"

namespace ilg = interaction_lane_grid;
namespace core = interaction_lane_grid::core;
namespace rg = interaction_lane_grid::ros_glue;

namespace {

// Point32 keeps float32: a vertex 300 m from the origin is exact to about 3e-5 m.
constexpr double kFloatTol = 1e-4;

core::LaneMap caseStudy(core::CaseStudy which, double centerline_step = 0.5) {
  core::LaneMapOptions opt;
  opt.centerline_step = centerline_step;
  return core::loadLaneMapFromString(core::caseStudyMapXml(which), opt, core::caseStudyName(which));
}

struct Scene {
  core::LaneMap map;
  core::Route route;
  core::AreaOfInterest aoi;
};

Scene scene(core::CaseStudy which) {
  Scene s{caseStudy(which), {}, {}};
  const core::CaseStudyDemo demo = core::caseStudyDemo(which);
  core::RouteFailure why;
  auto r = core::planRoute(s.map, demo.start_lanelet_id, demo.goal_lanelet_id, {}, 0.0, &why);
  if (!r) throw std::runtime_error("test route: " + why.reason);
  s.route = *r;
  s.aoi = core::computeAreaOfInterest(s.map, s.route, core::Point2(demo.x, demo.y), demo.yaw, 8.0);
  return s;
}

void expectPolylineEq(const core::Polyline& a, const core::Polyline& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR((a.points()[k] - b.points()[k]).norm(), 0.0, 1e-9) << what << " vertex " << k;
  }
}

void expectLaneMapEq(const core::LaneMap& a, const core::LaneMap& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const core::Lane& x = a.lanes()[i];
    const core::Lane& y = b.lanes()[i];
    const std::string what = "lane " + std::to_string(x.id);
    ASSERT_EQ(x.id, y.id) << what;
    EXPECT_EQ(x.lanelet_id, y.lanelet_id) << what;
    EXPECT_EQ(x.reversed, y.reversed) << what;
    EXPECT_EQ(x.subtype_name, y.subtype_name) << what;
    EXPECT_EQ(x.location, y.location) << what;
    EXPECT_EQ(x.vehicle, y.vehicle) << what;
    EXPECT_EQ(x.participants, y.participants) << what;
    EXPECT_EQ(x.vru(), y.vru()) << what;
    // The VRU conflicts seen from a vehicle lane are rebuilt from the VRU lanes' relations.
    ASSERT_EQ(a.vruConflicts(x.id).size(), b.vruConflicts(y.id).size()) << what;
    for (std::size_t k = 0; k < a.vruConflicts(x.id).size(); ++k) {
      EXPECT_EQ(a.vruConflicts(x.id)[k].vru_lane, b.vruConflicts(y.id)[k].vru_lane) << what;
      EXPECT_EQ(a.vruConflicts(x.id)[k].conflict, b.vruConflicts(y.id)[k].conflict) << what;
    }
    EXPECT_EQ(x.speed_limit_mps, y.speed_limit_mps) << what;
    EXPECT_EQ(x.speed_limit_source, y.speed_limit_source) << what;
    EXPECT_DOUBLE_EQ(x.centerline_step, y.centerline_step) << what;
    expectPolylineEq(x.left.line, y.left.line, what + " left bound");
    expectPolylineEq(x.right.line, y.right.line, what + " right bound");
    EXPECT_EQ(x.left.z, y.left.z) << what;
    EXPECT_EQ(x.right.z, y.right.z) << what;
    expectPolylineEq(x.centerline, y.centerline, what + " centerline");
    ASSERT_EQ(x.t_at_vertex.size(), y.t_at_vertex.size()) << what;
    for (std::size_t k = 0; k < x.t_at_vertex.size(); ++k) EXPECT_NEAR(x.t_at_vertex[k], y.t_at_vertex[k], 1e-12);
    ASSERT_EQ(x.width.size(), y.width.size()) << what;
    for (std::size_t k = 0; k < x.width.size(); ++k) EXPECT_NEAR(x.width[k], y.width[k], 1e-9) << what;

    const core::LaneRelations& p = a.relations(x.id);
    const core::LaneRelations& q = b.relations(y.id);
    EXPECT_EQ(p.successors, q.successors) << what;
    EXPECT_EQ(p.predecessors, q.predecessors) << what;
    auto neighbourEq = [&](const std::optional<core::Neighbour>& n, const std::optional<core::Neighbour>& m,
                           const char* side) {
      ASSERT_EQ(n.has_value(), m.has_value()) << what << " " << side;
      if (n) {
        EXPECT_EQ(n->id, m->id) << what << " " << side;
        EXPECT_EQ(n->lane_change_allowed, m->lane_change_allowed) << what << " " << side;
      }
    };
    neighbourEq(p.left, q.left, "left");
    neighbourEq(p.right, q.right, "right");
    neighbourEq(p.oncoming_left, q.oncoming_left, "oncoming_left");
    EXPECT_EQ(p.reverse, q.reverse) << what;
    ASSERT_EQ(p.conflicts.size(), q.conflicts.size()) << what;
    for (std::size_t k = 0; k < p.conflicts.size(); ++k) {
      const core::Conflict& c = p.conflicts[k];
      const core::Conflict& d = q.conflicts[k];
      EXPECT_EQ(c.other, d.other) << what;
      EXPECT_EQ(c.type, d.type) << what;
      EXPECT_DOUBLE_EQ(c.area, d.area) << what;
      EXPECT_DOUBLE_EQ(c.s_begin, d.s_begin) << what;
      EXPECT_DOUBLE_EQ(c.s_end, d.s_end) << what;
      EXPECT_DOUBLE_EQ(c.other_s_begin, d.other_s_begin) << what;
      EXPECT_DOUBLE_EQ(c.other_s_end, d.other_s_end) << what;
      EXPECT_EQ(c.priority, d.priority) << what;
      EXPECT_EQ(c.signalized, d.signalized) << what;
      EXPECT_EQ(c.priority_carried, d.priority_carried) << what;
    }
  }
  EXPECT_EQ(a.report().source, b.report().source);
  EXPECT_DOUBLE_EQ(a.report().origin.lat, b.report().origin.lat);
  EXPECT_DOUBLE_EQ(a.report().origin.lon, b.report().origin.lon);
  EXPECT_EQ(a.report().origin_source, b.report().origin_source);
}

class LaneMapRoundTrip : public ::testing::TestWithParam<core::CaseStudy> {};

TEST_P(LaneMapRoundTrip, EveryLaneAndRelationComesBack) {
  const core::LaneMap map = caseStudy(GetParam());
  ASSERT_GT(map.size(), 0u);
  ilg::LaneMap msg;
  rg::toMsg(map, msg);
  EXPECT_EQ(rg::checkLaneMap(msg), std::nullopt);
  expectLaneMapEq(map, rg::fromMsg(msg));
}

INSTANTIATE_TEST_SUITE_P(CaseStudies, LaneMapRoundTrip,
                         ::testing::Values(core::CaseStudy::TIntersection, core::CaseStudy::Overtaking,
                                           core::CaseStudy::Roundabout, core::CaseStudy::UrbanCrossing));

// The lane-map server's centerline_step is a parameter: the receiver must rebuild the sender's centerline, not one
// at its own default step (before, fromMsg always used 0.5 m and stations meant different places on curves).
TEST(LaneMapConversion, KeepsTheSendersCenterlineStep) {
  for (double step : {0.2, 1.0, 2.5}) {
    const core::LaneMap map = caseStudy(core::CaseStudy::Roundabout, step);
    ilg::LaneMap msg;
    rg::toMsg(map, msg);
    const core::LaneMap back = rg::fromMsg(msg);
    expectLaneMapEq(map, back);
    for (const core::Lane& l : back.lanes()) EXPECT_DOUBLE_EQ(l.centerline_step, step);
  }
}

TEST(LaneMapConversion, RejectsACenterlineItsBoundsDoNotGive) {
  const core::LaneMap map = caseStudy(core::CaseStudy::TIntersection);
  ilg::LaneMap msg;
  rg::toMsg(map, msg);
  ASSERT_FALSE(msg.lanes.empty());
  ilg::LaneMap moved = msg;
  moved.lanes[0].centerline[1].y += 0.05;  // 5 cm off: a different map than the bounds say
  EXPECT_THROW(rg::fromMsg(moved), core::InvalidArgument);
  ilg::LaneMap other_step = msg;
  other_step.lanes[0].centerline_step = 2.0;  // the bounds at 2 m give fewer points than the message carries
  EXPECT_THROW(rg::fromMsg(other_step), core::InvalidArgument);
  ilg::LaneMap no_step = msg;
  no_step.lanes[0].centerline_step = 0.0;  // a sender that does not fill the field (an old bag)
  ASSERT_NE(rg::checkLaneMap(no_step), std::nullopt);
  EXPECT_NE(rg::checkLaneMap(no_step)->find("centerline_step"), std::string::npos) << *rg::checkLaneMap(no_step);
}

void expectAoiEq(const core::AreaOfInterest& a, const core::AreaOfInterest& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_NEAR((a.ego_xy - b.ego_xy).norm(), 0.0, 1e-9);
  EXPECT_NEAR(std::remainder(a.ego_yaw - b.ego_yaw, 2.0 * M_PI), 0.0, 1e-12);
  EXPECT_EQ(a.ego_lane, b.ego_lane);
  EXPECT_DOUBLE_EQ(a.ego_s, b.ego_s);
  EXPECT_DOUBLE_EQ(a.horizon, b.horizon);
  EXPECT_DOUBLE_EQ(a.path_length_ahead, b.path_length_ahead);
  ASSERT_EQ(a.path.size(), b.path.size());
  for (std::size_t i = 0; i < a.path.size(); ++i) {
    EXPECT_EQ(a.path[i].lane, b.path[i].lane);
    EXPECT_DOUBLE_EQ(a.path[i].s_begin, b.path[i].s_begin);
    EXPECT_DOUBLE_EQ(a.path[i].s_end, b.path[i].s_end);
    EXPECT_EQ(a.path[i].via, b.path[i].via) << "path piece " << i;
    EXPECT_EQ(a.path[i].behind, b.path[i].behind) << "path piece " << i;
  }
  ASSERT_EQ(a.lanes.size(), b.lanes.size());
  for (std::size_t i = 0; i < a.lanes.size(); ++i) {
    const core::AoiLane& x = a.lanes[i];
    const core::AoiLane& y = b.lanes[i];
    const std::string what = "AOI lane " + std::to_string(x.lane);
    EXPECT_EQ(x.lane, y.lane) << what;
    EXPECT_EQ(x.order, y.order) << what;
    EXPECT_EQ(x.type, y.type) << what;
    EXPECT_EQ(x.interacts_with, y.interacts_with) << what;
    EXPECT_EQ(x.leads_into, y.leads_into) << what;
    EXPECT_DOUBLE_EQ(x.interaction.s, y.interaction.s) << what;
    EXPECT_EQ(x.interaction.other, y.interaction.other) << what;
    EXPECT_DOUBLE_EQ(x.interaction.other_s, y.interaction.other_s) << what;
    EXPECT_DOUBLE_EQ(x.interaction.distance, y.interaction.distance) << what;
    EXPECT_EQ(x.priority, y.priority) << what;
    EXPECT_EQ(x.signalized, y.signalized) << what;
    EXPECT_EQ(x.participants, y.participants) << what;
    EXPECT_DOUBLE_EQ(x.s_begin, y.s_begin) << what;
    EXPECT_DOUBLE_EQ(x.s_end, y.s_end) << what;
    ASSERT_EQ(x.cells.size(), y.cells.size()) << what;
    for (std::size_t k = 0; k < x.cells.size(); ++k) {
      const core::AoiCell& c = x.cells[k];
      const core::AoiCell& d = y.cells[k];
      EXPECT_EQ(c.lane, d.lane) << what;
      EXPECT_EQ(c.index, d.index) << what;
      EXPECT_DOUBLE_EQ(c.s_begin, d.s_begin) << what;
      EXPECT_DOUBLE_EQ(c.s_end, d.s_end) << what;
      EXPECT_DOUBLE_EQ(c.distance, d.distance) << what;
      EXPECT_NEAR((c.center - d.center).norm(), 0.0, 1e-9) << what;
      ASSERT_EQ(c.polygon.size(), d.polygon.size()) << what;
      for (std::size_t v = 0; v < c.polygon.size(); ++v) {
        EXPECT_NEAR((c.polygon[v] - d.polygon[v]).norm(), 0.0, kFloatTol) << what << " cell " << k;
      }
    }
  }
}

class AoiRoundTrip : public ::testing::TestWithParam<core::CaseStudy> {};

TEST_P(AoiRoundTrip, EveryCarriedFieldComesBack) {
  const Scene s = scene(GetParam());
  if (GetParam() == core::CaseStudy::UrbanCrossing) {
    // The crosswalk (both directions) and the cycle lane are in the AOI: their participants must come back.
    std::size_t vru = 0;
    for (const core::AoiLane& l : s.aoi.lanes) vru += (l.participants & core::kParticipantVehicle) ? 0 : 1;
    EXPECT_GE(vru, 3u);
  }
  ASSERT_TRUE(s.aoi.ok()) << s.aoi.message;
  ASSERT_GT(s.aoi.cellCount(), 0u);
  ilg::AreaOfInterest msg;
  rg::toMsg(s.aoi, msg);
  EXPECT_EQ(rg::checkAreaOfInterest(msg), std::nullopt);
  expectAoiEq(s.aoi, rg::fromMsg(msg));
}

INSTANTIATE_TEST_SUITE_P(CaseStudies, AoiRoundTrip,
                         ::testing::Values(core::CaseStudy::TIntersection, core::CaseStudy::Overtaking,
                                           core::CaseStudy::Roundabout, core::CaseStudy::UrbanCrossing));

// Every status and interaction type the core has survives (an enum the converter clamps would turn into another).
TEST(AoiConversion, EveryStatusAndTypeComesBack) {
  for (int st = 0; st <= static_cast<int>(core::AoiStatus::DegenerateLane); ++st) {
    core::AreaOfInterest a;
    a.status = static_cast<core::AoiStatus>(st);
    for (int t = 0; t <= static_cast<int>(core::InteractionType::ChangingOncoming); ++t) {
      core::AoiLane l;
      l.lane = 100 + t;
      l.type = static_cast<core::InteractionType>(t);
      l.order = 1 + t % 2;
      l.priority = static_cast<core::ConflictPriority>(t % 5);
      l.participants = t % 3 == 0   ? core::kParticipantVehicle
                       : t % 3 == 1 ? core::kParticipantPedestrian
                                    : static_cast<uint8_t>(core::kParticipantPedestrian | core::kParticipantBicycle);
      a.lanes.push_back(l);
    }
    ilg::AreaOfInterest msg;
    rg::toMsg(a, msg);
    const core::AreaOfInterest b = rg::fromMsg(msg);
    EXPECT_EQ(b.status, a.status) << core::toString(a.status);
    ASSERT_EQ(b.lanes.size(), a.lanes.size());
    for (std::size_t i = 0; i < a.lanes.size(); ++i) {
      EXPECT_EQ(b.lanes[i].type, a.lanes[i].type) << core::toString(a.lanes[i].type);
      EXPECT_EQ(b.lanes[i].order, a.lanes[i].order);
      EXPECT_EQ(b.lanes[i].priority, a.lanes[i].priority);
      EXPECT_EQ(b.lanes[i].participants, a.lanes[i].participants);
    }
  }
}

// The path's transitions (issue 16): the characterizer nodelet gets the AOI as a message, and its decision view
// (core::egoStream) must be the core's own: a lane driven against its direction is not the ego's stream, a piece
// behind the ego is not either. Without path_via / path_behind (an older sender) the pieces are followed.
TEST(AoiConversion, ThePathsTransitionsComeBackAndTheEgoStreamIsTheCoresOwn) {
  core::AreaOfInterest a;
  a.ego_lane = 2;
  a.ego_s = 10.0;
  auto piece = [](core::LaneId lane, core::Transition via, bool behind, double s0) {
    core::PathPiece p;
    p.lane = lane;
    p.via = via;
    p.behind = behind;
    p.s_begin = s0;
    p.s_end = s0 + 10.0;
    return p;
  };
  a.path = {piece(2, core::Transition::Follow, true, 0.0),
            piece(2, core::Transition::Start, false, 0.0),
            piece(4, core::Transition::ChangeLeft, false, 7.0),
            piece(5, core::Transition::ChangeOncoming, false, 0.0),
            piece(6, core::Transition::FollowOncoming, false, 0.0),
            piece(7, core::Transition::ReturnFromOncoming, false, 3.0),
            piece(8, core::Transition::ChangeRight, false, 2.5)};
  ilg::AreaOfInterest msg;
  rg::toMsg(a, msg);
  EXPECT_EQ(rg::checkAreaOfInterest(msg), std::nullopt);
  ASSERT_EQ(msg.path_via.size(), a.path.size());
  EXPECT_EQ(msg.path_via[2], 2);  // the lane change left, at path_s_begin 7 m
  const core::AreaOfInterest b = rg::fromMsg(msg);
  ASSERT_EQ(b.path.size(), a.path.size());
  for (std::size_t i = 0; i < a.path.size(); ++i) {
    EXPECT_EQ(b.path[i].via, a.path[i].via) << i;
    EXPECT_EQ(b.path[i].behind, a.path[i].behind) << i;
  }
  const auto want = core::egoStream(a), got = core::egoStream(b);
  ASSERT_EQ(got.size(), want.size());
  ASSERT_EQ(want.size(), 4u);  // 2 whole (the ego lane, not the piece behind), 4 from 7 m, 7 from 3 m, 8 from 2.5 m
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].lane, want[i].lane);
    EXPECT_DOUBLE_EQ(got[i].from, want[i].from);
  }
  // An older sender: no transitions, every piece followed.
  msg.path_via.clear();
  msg.path_behind.clear();
  EXPECT_EQ(rg::checkAreaOfInterest(msg), std::nullopt);
  const core::AreaOfInterest c = rg::fromMsg(msg);
  EXPECT_EQ(c.path[3].via, core::Transition::Follow);
  EXPECT_FALSE(c.path[0].behind);
}

TEST(RouteConversion, StepsAndTotalsGoIntoTheIntendedPath) {
  const Scene s = scene(core::CaseStudy::Overtaking);
  ilg::IntendedPath msg;
  rg::toMsg(s.route, msg);
  ASSERT_EQ(msg.lanes.size(), s.route.steps.size());
  ASSERT_EQ(msg.transitions.size(), s.route.steps.size());
  for (std::size_t i = 0; i < s.route.steps.size(); ++i) {
    EXPECT_EQ(msg.lanes[i], s.route.steps[i].lane);
    EXPECT_EQ(msg.transitions[i], static_cast<uint8_t>(s.route.steps[i].via));
  }
  EXPECT_EQ(msg.goal_lane, s.route.steps.back().lane);
  EXPECT_DOUBLE_EQ(msg.length, s.route.length);
  EXPECT_EQ(msg.lane_changes, s.route.lane_changes);
  EXPECT_DOUBLE_EQ(msg.ego_s, s.route.start_s);
  // And back: the message's lanes are a valid route on the same map.
  const auto again = core::routeFromLanes(s.map, msg.lanes, {}, msg.ego_s);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->laneIds(), s.route.laneIds());
  EXPECT_NEAR(again->length, s.route.length, 1e-6);
}

core::TrackedObject someObject(int32_t id) {
  core::TrackedObject o;
  o.id = id;
  o.cls = static_cast<core::ObjectClass>(id % 5);
  o.box.centre = core::Point2(12.25 + id, -3.5);
  o.box.yaw = -2.75 + 0.5 * id;
  o.box.length = 4.25;
  o.box.width = 1.75;
  o.z_bottom = 0.125;
  o.height = 1.5;
  o.velocity = Eigen::Vector2d(3.5, -1.25);
  o.yaw_rate = 0.25;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) o.covariance(r, c) = 0.5 * (r + 1) + 0.125 * c;
  o.quality = 0.75;
  o.age = 2.5;
  o.hits = 17;
  o.moving = id % 2 == 0;
  // The seen part (issue 15): unknown (0, the whole box) for some, a part at either end for others.
  o.seen_length = id % 3 == 0 ? 0.0 : 1.25 + 0.5 * (id % 3);
  o.seen_width = id % 4 == 0 ? 0.0 : 1.5;
  o.seen_offset = Eigen::Vector2d(id % 2 == 0 ? 0.75 : -1.5, 0.125);
  return o;
}

TEST(ObjectConversion, EveryFieldComesBack) {
  ilg::TrackedObjectArray arr;
  std::vector<core::TrackedObject> in;
  for (int32_t id = 0; id < 10; ++id) {  // every class, both moving states, yaws all round
    in.push_back(someObject(id));
    ilg::TrackedObject m;
    rg::toMsg(in.back(), m);
    arr.objects.push_back(m);
  }
  EXPECT_EQ(rg::checkObjects(arr), std::nullopt);
  const std::vector<core::TrackedObject> out = rg::fromMsg(arr);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const core::TrackedObject& a = in[i];
    const core::TrackedObject& b = out[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.cls, b.cls);
    EXPECT_NEAR((a.box.centre - b.box.centre).norm(), 0.0, 1e-12);
    EXPECT_NEAR(std::remainder(a.box.yaw - b.box.yaw, 2.0 * M_PI), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(a.box.length, b.box.length);
    EXPECT_DOUBLE_EQ(a.box.width, b.box.width);
    EXPECT_DOUBLE_EQ(a.z_bottom, b.z_bottom);
    EXPECT_DOUBLE_EQ(a.height, b.height);
    EXPECT_NEAR((a.velocity - b.velocity).norm(), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(a.yaw_rate, b.yaw_rate);  // values chosen exact in float32
    EXPECT_TRUE(a.covariance.isApprox(b.covariance, 1e-7));
    EXPECT_DOUBLE_EQ(a.quality, b.quality);
    EXPECT_DOUBLE_EQ(a.age, b.age);
    EXPECT_EQ(a.hits, b.hits);
    EXPECT_EQ(a.moving, b.moving);
    EXPECT_DOUBLE_EQ(a.seen_length, b.seen_length);  // values chosen exact in float32
    EXPECT_DOUBLE_EQ(a.seen_width, b.seen_width);
    EXPECT_DOUBLE_EQ(a.seen_offset.x(), b.seen_offset.x());
    EXPECT_DOUBLE_EQ(a.seen_offset.y(), b.seen_offset.y());
    EXPECT_NEAR(arr.objects[i].speed, a.speed(), 1e-6);
  }
}

// LaneGrid has no fromMsg (the core never reads it back): every field of the message is checked against the
// result and the AOI it came from, on a characterized grid with every state present.
TEST(LaneGridConversion, EveryFieldIsTheResultsAndCellsKeepTheirAoiPolygon) {
  const Scene s = scene(core::CaseStudy::TIntersection);
  core::LaneGridResult r;
  int n = 0;
  for (const core::AoiLane& al : s.aoi.lanes) {
    core::GridLane gl;
    gl.lane = al.lane;
    gl.order = al.order;
    gl.type = al.type;
    gl.interaction_distance = al.interaction.distance;
    gl.speed_limit = 13.9;
    gl.visible_distance = 40.5 + n;
    gl.first_occupied_index = n;
    gl.first_occupied_object = 7 + n;
    gl.first_occupied_speed = 4.5;
    gl.first_occupied_distance = 12.5;
    gl.worst_case_arrival = 3.25;
    for (int k = 0; k < 6; ++k) gl.length_by_state[k] = 1.5 * k + n;
    for (const core::AoiCell& c : al.cells) {
      core::GridCell g;
      g.index = c.index;
      g.state = static_cast<core::CellState>(n % 6);
      g.base_state = static_cast<core::CellState>((n + 3) % 6);
      g.free = 0.25, g.occupied = 0.125, g.hidden = 0.5, g.unknown = 0.125;
      g.s_begin = c.s_begin, g.s_end = c.s_end, g.distance = c.distance;
      g.occupying_object = n % 3 - 1;
      g.cause_object = n % 4 - 1;
      // Every kind of earliest arrival: already, in 2.5 s, never.
      g.earliest_arrival = n % 3 == 0 ? 0.0 : n % 3 == 1 ? 2.5 + n : std::numeric_limits<double>::infinity();
      g.provably_empty = n % 2 == 1;
      gl.cells.push_back(g);
      ++n;
    }
    r.lanes.push_back(gl);
  }
  std::reverse(r.lanes.begin(), r.lanes.end());  // the polygon must follow the lane id, not the position
  ilg::LaneGrid msg;
  rg::toMsg(r, s.aoi, msg);
  ASSERT_EQ(msg.lanes.size(), r.lanes.size());
  for (std::size_t i = 0; i < r.lanes.size(); ++i) {
    const core::GridLane& g = r.lanes[i];
    const ilg::LaneGridLane& m = msg.lanes[i];
    const core::AoiLane* al = s.aoi.find(g.lane);
    ASSERT_NE(al, nullptr);
    EXPECT_EQ(m.lane, g.lane);
    EXPECT_EQ(m.order, g.order);
    EXPECT_EQ(m.type, static_cast<uint8_t>(g.type));
    EXPECT_DOUBLE_EQ(m.interaction_distance, g.interaction_distance);
    EXPECT_DOUBLE_EQ(m.speed_limit, g.speed_limit);
    EXPECT_DOUBLE_EQ(m.visible_distance, g.visible_distance);
    EXPECT_EQ(m.first_occupied_index, g.first_occupied_index);
    EXPECT_EQ(m.first_occupied_object, g.first_occupied_object);
    EXPECT_FLOAT_EQ(m.first_occupied_speed, static_cast<float>(g.first_occupied_speed));
    EXPECT_DOUBLE_EQ(m.first_occupied_distance, g.first_occupied_distance);
    EXPECT_DOUBLE_EQ(m.worst_case_arrival, g.worst_case_arrival);
    const double lengths[6] = {m.free_length,   m.occupied_length, m.protected_length,
                               m.safety_length, m.hidden_length,   m.unknown_length};
    for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(lengths[k], g.length_by_state[k]) << "state " << k;
    ASSERT_EQ(m.cells.size(), g.cells.size());
    for (std::size_t k = 0; k < g.cells.size(); ++k) {
      const core::GridCell& c = g.cells[k];
      const ilg::LaneGridCell& mc = m.cells[k];
      EXPECT_EQ(mc.index, c.index);
      EXPECT_EQ(mc.state, static_cast<uint8_t>(c.state));
      EXPECT_EQ(mc.base_state, static_cast<uint8_t>(c.base_state));
      EXPECT_FLOAT_EQ(mc.free_fraction, static_cast<float>(c.free));
      EXPECT_FLOAT_EQ(mc.occupied_fraction, static_cast<float>(c.occupied));
      EXPECT_FLOAT_EQ(mc.hidden_fraction, static_cast<float>(c.hidden));
      EXPECT_FLOAT_EQ(mc.unknown_fraction, static_cast<float>(c.unknown));
      EXPECT_DOUBLE_EQ(mc.s_begin, c.s_begin);
      EXPECT_DOUBLE_EQ(mc.s_end, c.s_end);
      EXPECT_DOUBLE_EQ(mc.distance, c.distance);
      EXPECT_EQ(mc.occupying_object, c.occupying_object);
      EXPECT_EQ(mc.cause_object, c.cause_object);
      if (std::isfinite(c.earliest_arrival)) {
        EXPECT_FLOAT_EQ(mc.earliest_arrival, static_cast<float>(c.earliest_arrival));
      } else {
        EXPECT_FLOAT_EQ(mc.earliest_arrival, -1.0f) << "never: -1";
      }
      EXPECT_EQ(mc.provably_empty, c.provably_empty);
      const core::Ring2& ring = al->cells[k].polygon;
      ASSERT_EQ(mc.polygon.size(), ring.size());
      for (std::size_t v = 0; v < ring.size(); ++v) {
        EXPECT_NEAR(mc.polygon[v].x, ring[v].x(), kFloatTol);
        EXPECT_NEAR(mc.polygon[v].y, ring[v].y(), kFloatTol);
      }
    }
  }
  // State codes are the message's constants.
  EXPECT_EQ(static_cast<int>(core::CellState::Free), ilg::LaneGridCell::FREE);
  EXPECT_EQ(static_cast<int>(core::CellState::Occupied), ilg::LaneGridCell::OCCUPIED);
  EXPECT_EQ(static_cast<int>(core::CellState::Protected), ilg::LaneGridCell::PROTECTED);
  EXPECT_EQ(static_cast<int>(core::CellState::Safety), ilg::LaneGridCell::SAFETY);
  EXPECT_EQ(static_cast<int>(core::CellState::Hidden), ilg::LaneGridCell::HIDDEN);
  EXPECT_EQ(static_cast<int>(core::CellState::Unknown), ilg::LaneGridCell::UNKNOWN);
}

}  // namespace
