#pragma once

/// @file
/// Multi-object tracker of road users in a fixed frame (odom or map): a constant-velocity Kalman filter per track on
/// (x, y, vx, vy) with a separate heading filter (yaw, yaw rate), gated greedy association (confirmed tracks first),
/// birth after N hits, death after M misses, and a reset when time jumps. Its input is the Clusterer's detections, its
/// output the TrackedObject list the grid characterisation consumes (paper section IV: footprint, speed of every road
/// user).
///
/// Extents: a track's length and width are the largest seen along its axes (the points of every scan, aligned to
/// the track's heading; a view shrinks them, slowly, only when it showed the axis whole), and at least the class
/// prior (TrackingParams::car_length, truck_length, ...) for the unseen part. A truck's or bus's length prior holds
/// until the length has been seen end to end, i.e. a side face was in view with its far end at a grazing angle of
/// at least closing_view_angle and showing no less than seen before (a side seen from behind-left shows the whole
/// length); from then on it no longer applies, so an 8 m truck is not a 10 m box. The other priors (widths, a car's
/// length) stay floors: they vary less within the class than the returns at range fall short of a face's ends.
/// The box centre is not measured as the detection's centre: the cluster is re-grown to the track's size from the
/// corner the sensor saw (the sides facing the sensor are true edges), so the centre stays put while the visible
/// part changes; when the size changes (more seen, the prior dropped, the class changed) the track's centre is moved
/// with it, the seen corner fixed, before the filter update, so growth is never read as motion (a parked truck).
/// Heading: the L-shape fit's axes and the velocity's direction (front/back once moving); the lane is not an input
/// of the tracker (the Objects nodelet has no map), so an ambiguous one-face view takes the track's history, and for
/// a new track the line of sight (Clusterer).
/// Seen part (issue 15): each published object says which part of its box the tracker vouches for
/// (TrackedObject::seen_length, seen_width, seen_offset): an axis seen end to end, or whose prior is a floor (widths,
/// a car's length: they vary little within the class), is whole; a truck's (or van's, bus's) length not yet seen end
/// to end is the length seen (a truck's or bus's at least 5.5 m, the shortest truck: a tractor unit; a van's only
/// what was seen), at the end the sensor saw last, and the prior's part beyond it is a guess.
/// Vans: a tall track with a van's seen width gets van priors (TrackingParams::van_length), not a truck's.
/// Units: metres, radians, seconds; stamps int64 nanoseconds.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/objects.hpp"

namespace interaction_lane_grid {
namespace core {

/// Parameters of Tracker.
struct TrackingParams {
  double accel_sigma = 1.5;      ///< white-acceleration noise of the constant-velocity model [m/s^2], > 0
  double position_sigma = 0.15;  ///< noise of a measured box centre when the whole box was seen [m], > 0
  /// Extra centre noise per metre of box grown beyond the points (unseen sides are guessed) [m/m], >= 0. Counted
  /// when the box is grown from another corner than in the track's last update (a new track, the sensor past the
  /// box's end or side); grown from the same corner the guess is an offset that stays, not noise.
  double unseen_sigma_per_m = 0.25;
  /// Cross-range noise of a measured centre per metre of range [rad], >= 0: across the line of sight a face's ends
  /// are known only to the returns' spacing, range x the LiDAR's azimuth step (0.2 deg: a VLP-32C or an HDL-64 at
  /// 10 Hz; 0.33 m at 95 m). Added (in quadrature) to position_sigma across the line of sight, so that a far face
  /// whose returns come and go does not read as sideways motion (a parked car's first track flagged moving at
  /// 1.3 m/s, issue 15).
  double azimuth_sigma = 0.2 * M_PI / 180.0;
  double init_velocity_sigma = 15.0;     ///< velocity prior of a new track [m/s], > 0 (covers an unknown speed)
  double gate_chi2 = 9.21;               ///< Mahalanobis gate on the centre innovation (2 dof: 9.21 = 99 %), > 0
  double max_gate_distance = 5.0;        ///< no association beyond this centre distance [m], > 0
  uint32_t birth_hits = 3;               ///< hits that confirm a track (it is reported from then on), >= 1
  uint32_t max_misses_tentative = 2;     ///< consecutive misses that delete an unconfirmed track, >= 1
  uint32_t max_misses = 5;               ///< consecutive misses that delete a confirmed track, >= 1
  int64_t max_time_gap_ns = 1000000000;  ///< a longer gap between updates clears every track [ns], > 0
  double moving_speed = 1.0;             ///< a track becomes moving above this speed (and 2 sigma above 0) [m/s], > 0
  double stopped_speed = 0.5;  ///< a moving track becomes stopped below this speed [m/s], in [0, moving_speed]
  double heading_speed = 3.0;  ///< above this speed the velocity's direction also measures the heading [m/s], > 0
  double fit_heading_sigma = 3.0 * M_PI / 180.0;  ///< heading noise of an L-shape fit [rad], > 0
  double yaw_accel_sigma = 1.0;  ///< random walk of the yaw rate: how fast turning may start [rad/s^2], > 0
  double merge_distance = 1.0;   ///< confirmed tracks with centres closer than this are one (fewer hits go) [m], 0: off
  /// Smoothing gains of the seen size: growth is immediate by default (seen extents are lower bounds of the real
  /// size: the box is the largest consistent with the points), shrinking slow (recovers from a frame where two
  /// objects merged). In [0, 1].
  double size_grow_gain = 1.0;
  double size_shrink_gain = 0.02;
  /// Priors of the unseen part [m]: a car's box is at least car_length x car_width, a truck's (and bus's) at least
  /// truck_width wide and truck_length long until its length has been seen end to end. In [0.5, 30] (lengths) and
  /// [0.5, 5] (widths). Other classes: defaultSize().
  double car_length = 4.5;
  double car_width = 1.8;
  double truck_length = 10.0;
  double truck_width = 2.5;
  /// A van is not a 10 m truck (issue 15): a truck-class track (tall: its points span >= 2 m in height) whose width
  /// has been seen end to end and is at most van_max_width, and whose length seen so far is at most van_max_length,
  /// gets the van's priors, van_length x van_width, instead of the truck's. Vans (and minibuses) are 1.9-2.1 m wide
  /// and 5-7 m long; trucks and buses 2.5-2.6 m wide. The width tells them apart, not the height: the clusterer's
  /// height band (ClusteringParams::max_height, 2.5 m) cuts a 2.5 m van's points where it cuts a 3.5 m truck's. A
  /// wider view later (the seen width only grows) or a longer seen length makes it a truck again. Lengths in
  /// [0.5, 30], widths in [0.5, 5] [m].
  double van_length = 6.0;
  double van_width = 2.0;
  double van_max_width = 2.3;
  double van_max_length = 7.0;
  /// An axis is seen end to end when a face along it was in view with its far end at least this grazing angle
  /// [rad], in (0, pi/4], and the view showed no less of it than seen before: at 10 deg and 0.2 deg azimuth steps
  /// the returns are ~0.4 m apart along the face at 20 m (the side of a truck in the next lane: its far end within
  /// ~13 m).
  double closing_view_angle = 10.0 * M_PI / 180.0;
  /// Pedestrians and two-wheelers (issue 17). They walk at speeds a car would be called stopped at: such a track
  /// becomes moving above vru_moving_speed [m/s] (> 0, and 2 sigma above 0) and stopped below vru_stopped_speed
  /// [m/s] (in [0, vru_moving_speed]). A pedestrian-sized track faster than max_pedestrian_speed [m/s] (> 0; a
  /// runner) is a two-wheeler seen end-on, and stays one. Two such tracks are one only when their centres are closer
  /// than vru_merge_distance [m] (>= 0; two people side by side are 0.5-0.8 m apart), not merge_distance.
  double vru_moving_speed = 0.5;
  double vru_stopped_speed = 0.2;
  double max_pedestrian_speed = 4.0;
  double vru_merge_distance = 0.4;

  /// @throws InvalidArgument naming the first field out of its documented domain.
  void validate() const;
};

/// What an update did with time.
enum class TrackerStatus : uint8_t {
  Ok = 0,
  FirstUpdate,         ///< no previous stamp (construction or reset())
  ResetTimeBackwards,  ///< stamp earlier than the previous one (bag loop, clock reset): every track was cleared
  ResetTimeGap,        ///< gap above max_time_gap_ns: every track was cleared
};
const char* toString(TrackerStatus s);

/// Summary of one update, for diagnostics and logging.
struct TrackerReport {
  TrackerStatus status = TrackerStatus::Ok;
  double dt = 0.0;                 ///< since the previous update [s] (0 after a reset)
  std::size_t cleared_tracks = 0;  ///< tracks dropped by a reset
  std::size_t associated = 0;      ///< detections matched to a track
  std::size_t created = 0;         ///< new tentative tracks
  std::size_t confirmed = 0;       ///< tracks confirmed in this update
  std::size_t deleted = 0;         ///< tracks deleted (misses, merges)
  std::size_t ignored = 0;         ///< detections with non-finite fields, skipped
};

/// Tracks road users from one detection list per scan. Not thread-safe. After warm-up, update() does not allocate
/// unless the number of tracks or detections grows beyond what it has seen.
class Tracker {
 public:
  /// @throws InvalidArgument if @p params is invalid.
  explicit Tracker(const TrackingParams& params = TrackingParams());

  const TrackingParams& params() const { return params_; }
  /// New parameters for the next update(), the tracks kept (live tuning). @throws InvalidArgument if invalid.
  void setParams(const TrackingParams& params) {
    params.validate();
    params_ = params;
  }

  /// Predicts every track to @p stamp_ns, associates @p detections (fixed frame, from one scan whose stamp is
  /// @p stamp_ns) and updates, creates and deletes tracks. An empty list just ages the tracks. Time going backwards
  /// or jumping forward by more than max_time_gap_ns clears the tracks first (see the report's status). Stamps equal
  /// to the previous one are accepted (no prediction).
  TrackerReport update(int64_t stamp_ns, const std::vector<Detection>& detections);

  /// Confirmed tracks at the last update's stamp, fixed frame. Ids are unique over the tracker's life. The box is
  /// the track's (heading from the fit and the velocity, front = direction of motion once it moved; size = the
  /// largest seen, at least the class prior on axes not seen end to end); covariance is the filter's on (x, y, vx, vy);
  /// quality = min(1, hits / (2 birth_hits)) * (1 - misses / max_misses); moving has hysteresis (moving_speed /
  /// stopped_speed).
  const std::vector<TrackedObject>& objects() const { return objects_; }

  /// Forgets every track and the last stamp (ids keep counting up).
  void reset();

  /// Tracks including unconfirmed ones.
  std::size_t numTracks() const { return tracks_.size(); }

 private:
  struct Track {
    Eigen::Vector4d x = Eigen::Vector4d::Zero();  // x, y, vx, vy
    Eigen::Matrix4d p = Eigen::Matrix4d::Identity();
    double yaw = 0.0, yaw_rate = 0.0;                     // heading filter state [rad, rad/s]
    Eigen::Matrix2d yaw_p = Eigen::Matrix2d::Identity();  // its covariance
    double seen_length = 0.0, seen_width = 0.0;           // largest extents seen along / across yaw, smoothed
    bool length_closed = false, width_closed = false;     // axis seen end to end (no length prior; known centre)
    int8_t anchor_a = 0, anchor_b = 0;  // the axes' ends the box was grown from in the last update (+-1; 0: none)
    // The end of the box the sensor saw at the last matched view (+1: the front, -1: the rear): the seen part of a
    // length not seen end to end lies there, its prior part beyond.
    double near_along = 1.0;
    double z_bottom = 0.0, height = 0.0;
    ObjectClass cls = ObjectClass::Unknown;
    int32_t id = 0;  // 0 until confirmed
    uint32_t hits = 0, misses = 0;
    int64_t birth_ns = 0;
    bool moving = false;
    bool matched = false;
    bool too_fast_to_walk = false;  // was surely faster than max_pedestrian_speed: a two-wheeler, not a pedestrian
  };
  struct Candidate {
    double cost;
    uint32_t track, detection;
    bool confirmed;
  };
  struct Measurement {
    Eigen::Vector2d z;
    Eigen::Matrix2d r;
    OrientedBox2 aligned;                             // the detection's observed box on the track's axes
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();  // move of the track's centre as its box grows to hold it [m]
  };

  void predict(Track& t, double dt) const;
  Eigen::Vector2d boxSize(const Track& t) const;
  Eigen::Vector2d priorSize(const Track& t) const;
  /// A truck-class track with a van's seen width and length (TrackingParams::van_max_width, van_max_length).
  bool isVan(const Track& t) const;
  /// Which end of the box (along the track's heading) faces @p viewpoint.
  static void nearEnds(Track& t, const Point2& viewpoint);
  /// A truck's (or bus's) length seen end to end replaces its prior; every other prior stays a floor.
  static bool dropsLengthPrior(const Track& t);
  /// Whether a detection's box on the track's axes shows its length / its width end to end.
  Eigen::Matrix<bool, 2, 1> seenWhole(const OrientedBox2& aligned, const Point2& viewpoint) const;
  /// The same, and showing no less than the track has seen of each axis.
  Eigen::Matrix<bool, 2, 1> wholeView(const Track& t, const OrientedBox2& aligned, const Point2& viewpoint) const;
  Measurement measure(const Track& t, const Detection& d) const;
  void correct(Track& t, const Detection& d, const Measurement& m) const;
  void correctHeading(Track& t, const Detection& d) const;
  void startTrack(const Detection& d, int64_t stamp_ns);
  void publish(int64_t stamp_ns);

  TrackingParams params_;
  std::vector<Track> tracks_;
  std::vector<Candidate> candidates_;
  std::vector<char> detection_used_;
  std::vector<TrackedObject> objects_;
  int64_t last_stamp_ns_ = 0;
  bool has_stamp_ = false;
  int32_t next_id_ = 1;
};

}  // namespace core
}  // namespace interaction_lane_grid
