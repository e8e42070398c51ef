// make snapshot, checked. scripts/snapshot.sh plays the T-intersection through the stack under Xvfb with the
// four-panel view (launch/four_panel.launch: one four_panel_view window of 1400 x 900) and captures the screen: four
// 700 x 450 tiles, each a title and status line over a 3-D view (1 operational top left, 2 tactical top right,
// 3 strategic bottom left, 4 lane grid bottom right). Each view must be nearly its whole tile and hold its panel's
// colours, no status line may be in error, no RViz plugin may have failed to load and no node may have died or
// dumped core. While the scene is held, a click with RViz's Select tool on a cell must box that cell and show it in
// the view's Selection overlay. One run of the script serves all three tests.

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "interaction_lane_grid/AoiLane.h"
#include "interaction_lane_grid/LaneGridCell.h"
#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"

namespace fs = std::filesystem;
namespace rg = interaction_lane_grid::ros_glue;
namespace core = interaction_lane_grid::core;
using interaction_lane_grid::LaneGridCell;

namespace {
constexpr int kTileWidth = 700;
constexpr int kTileHeight = 450;

struct Rgb {
  double r, g, b;
};

// The Selection overlay of four_panel_view (src/rviz/four_panel_view/four_panel_view.h): its size and margin [px],
// in the view's corner farthest from the click.
constexpr int kSelectionWidth = 330;
constexpr int kSelectionHeight = 270;
constexpr int kSelectionMargin = 6;

// Background Color of every rviz/four_panel_*.rviz.
constexpr Rgb kBackground{30, 30, 30};

Rgb rgb255(const std_msgs::ColorRGBA& c) { return {255.0 * c.r, 255.0 * c.g, 255.0 * c.b}; }

Rgb blend(const Rgb& top, double alpha, const Rgb& under) {
  return {alpha * top.r + (1 - alpha) * under.r, alpha * top.g + (1 - alpha) * under.g,
          alpha * top.b + (1 - alpha) * under.b};
}

// What the cells are drawn over: the lane map's fill (lane_map_conversions.cpp, (0.35, 0.35, 0.38) at alpha 0.6)
// on the background, (66, 66, 70).
Rgb laneFill() { return blend({0.35 * 255, 0.35 * 255, 0.38 * 255}, 0.6, kBackground); }

// A palette colour drawn at alpha over the lane fill, as the displays' alpha-blended cells come out.
Rgb onLane(const std_msgs::ColorRGBA& c, double alpha) { return blend(rgb255(c), alpha, laneFill()); }

// A LaneGrid cell of this state as the display draws it (Alpha 0.85 in four_panel_4_lane_grid.rviz): over the
// lane fill, the background, or a cell of another lane it overlaps (where AOI lanes cross or merge), whose colour
// shows through at 15 %.
std::vector<Rgb> cellColours(uint8_t state) {
  constexpr double kAlpha = 0.85;
  const Rgb top = rgb255(rg::stateColour(state, 1.0f));
  std::vector<Rgb> out{blend(top, kAlpha, laneFill()), blend(top, kAlpha, kBackground)};
  for (uint8_t under = LaneGridCell::FREE; under <= LaneGridCell::UNKNOWN; ++under) {
    out.push_back(blend(top, kAlpha, onLane(rg::stateColour(under, 1.0f), kAlpha)));
  }
  return out;
}

// Per channel. The same colour over the bare background instead of the lane fill differs by (1 - alpha) times
// (66, 66, 70) - (30, 30, 30): at most 6 at alpha 0.85, 10 at 0.75; add 1 for 8-bit rounding. Every other colour
// drawn in the same view is more than that away in some channel (the closest: Hidden over Hidden (226, 39, 39)
// and the opaque merging outlines (242, 26, 26), 16 apart; Hidden (205, 42, 43) and the outlines 37), so a pixel
// counts for one colour only.
constexpr int kTolerance = 12;

bool near(const cv::Vec3b& p, const Rgb& c) {
  return std::abs(p[2] - c.r) <= kTolerance && std::abs(p[1] - c.g) <= kTolerance && std::abs(p[0] - c.b) <= kTolerance;
}

// Pixels of the area near any of the colours.
int countNear(const cv::Mat& bgr, const cv::Rect& area, const std::vector<Rgb>& colours) {
  int n = 0;
  for (int y = area.y; y < area.y + area.height; ++y) {
    for (int x = area.x; x < area.x + area.width; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      for (const Rgb& c : colours) {
        if (near(p, c)) {
          ++n;
          break;
        }
      }
    }
  }
  return n;
}

bool isBackground(const cv::Vec3b& p) { return p[0] == 30 && p[1] == 30 && p[2] == 30; }

// First and last index whose count passes min; -1, -1 when none does.
std::pair<int, int> span(const std::vector<int>& counts, int min) {
  int first = -1, last = -1;
  for (int i = 0; i < static_cast<int>(counts.size()); ++i) {
    if (counts[static_cast<std::size_t>(i)] <= min) continue;
    if (first < 0) first = i;
    last = i;
  }
  return {first, last};
}

// The 3-D view of a tile: the span of the rows and columns with many background pixels (the widgets around it
// have hardly any of that exact grey). Empty when the tile shows no view.
cv::Rect viewArea(const cv::Mat& bgr, const cv::Rect& tile) {
  std::vector<int> per_column(static_cast<std::size_t>(tile.width), 0);
  std::vector<int> per_row(static_cast<std::size_t>(tile.height), 0);
  for (int y = 0; y < tile.height; ++y) {
    for (int x = 0; x < tile.width; ++x) {
      if (!isBackground(bgr.at<cv::Vec3b>(tile.y + y, tile.x + x))) continue;
      ++per_column[static_cast<std::size_t>(x)];
      ++per_row[static_cast<std::size_t>(y)];
    }
  }
  const auto [x0, x1] = span(per_column, tile.height / 4);
  const auto [y0, y1] = span(per_row, tile.width / 6);
  if (x0 < 0 || y0 < 0) return {};
  return {tile.x + x0, tile.y + y0, x1 - x0 + 1, y1 - y0 + 1};
}

// The selected cell's box (RViz's cyan wire box) in `view`: pixels of strong green and blue and little red in `after`
// that were not so in `before` (a changing lane's outline, (0, 217, 230), is both times). RViz draws the box with its
// lit RVIZ/Cyan material: pure (0, 255, 255) along some edges, (18, 237, 213) or (16, 208, 209) along others (seen
// at 4.5 px/m). Returns the count; `bounds` gets their bounding box.
int newCyanPixels(const cv::Mat& before, const cv::Mat& after, const cv::Rect& view, cv::Rect* bounds) {
  const auto box_cyan = [](const cv::Vec3b& p) { return p[2] <= 40 && p[1] >= 200 && p[0] >= 200; };
  int cyan = 0;
  cv::Point lo(after.cols, after.rows), hi(-1, -1);
  for (int y = view.y; y < view.y + view.height; ++y) {
    for (int x = view.x; x < view.x + view.width; ++x) {
      if (!box_cyan(after.at<cv::Vec3b>(y, x)) || box_cyan(before.at<cv::Vec3b>(y, x))) continue;
      ++cyan;
      lo = {std::min(lo.x, x), std::min(lo.y, y)};
      hi = {std::max(hi.x, x), std::max(hi.y, y)};
    }
  }
  if (bounds != nullptr) *bounds = cyan > 0 ? cv::Rect(lo, hi + cv::Point(1, 1)) : cv::Rect();
  return cyan;
}

// Where the Selection overlay appears: the view's corner farthest from the click.
cv::Rect overlayRect(const cv::Rect& view, const cv::Point& click) {
  const int ox = click.x < view.x + view.width / 2 ? view.x + view.width - kSelectionWidth - kSelectionMargin
                                                   : view.x + kSelectionMargin;
  const int oy = click.y < view.y + view.height / 2 ? view.y + view.height - kSelectionHeight - kSelectionMargin
                                                    : view.y + kSelectionMargin;
  return {ox, oy, kSelectionWidth, kSelectionHeight};
}

bool isLight(const cv::Vec3b& p) { return p[0] > 200 && p[1] > 200 && p[2] > 200; }

int lightPixels(const cv::Mat& img, const cv::Rect& area) {
  int n = 0;
  for (int y = area.y; y < area.y + area.height; ++y) {
    for (int x = area.x; x < area.x + area.width; ++x) n += isLight(img.at<cv::Vec3b>(y, x));
  }
  return n;
}

bool onPath(const std::string& tool) { return std::system(("command -v " + tool + " > /dev/null 2>&1").c_str()) == 0; }

// A TCP port nobody listens on, for this run's ROS master (make test may run beside make snapshot or another
// checkout's tests). Nobody listening is not enough: two of these tests starting together both found 12111 free,
// and the second roslaunch met the first one's master ("run_id on parameter server does not match"). So a port is
// also claimed by an flock on /tmp/interaction_lane_grid_master_PORT.lock, held until this process ends (the kernel
// drops it however the process ends).
int freePort(int from) {
  for (int port = from; port < from + 200; ++port) {
    const std::string lock_file = "/tmp/interaction_lane_grid_master_" + std::to_string(port) + ".lock";
    const int lock = open(lock_file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (lock < 0) continue;
    if (flock(lock, LOCK_EX | LOCK_NB) != 0) {
      close(lock);
      continue;
    }
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
    close(fd);
    if (ok) return port;  // the lock stays held
    close(lock);
  }
  return from;
}

std::vector<std::string> lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string tail(const fs::path& file, std::size_t n) {
  const std::vector<std::string> l = lines(file);
  std::string out;
  for (std::size_t i = l.size() > n ? l.size() - n : 0; i < l.size(); ++i) out += l[i].substr(0, 300) + "\n";
  return out;
}

// How RViz and pluginlib report a display class that does not load, and roslaunch a node that died.
const std::vector<std::string> kLoadFailures = {
    "PluginlibFactory",     "failed to load",      "Failed to load library",
    "The plugin for class", "could not be loaded", "process has died",
};

std::vector<std::string> logProblems(const fs::path& launch_log, const fs::path& log_dir) {
  std::vector<std::string> found;
  std::vector<fs::path> files{launch_log};
  if (fs::exists(log_dir)) {
    for (const auto& e : fs::recursive_directory_iterator(log_dir)) {
      // The master's log holds its shutdown tracebacks (nodes gone before it): not the displays' business.
      if (e.is_regular_file() && e.path().filename() != "master.log") files.push_back(e.path());
    }
  }
  // roslaunch prints the nodes' errors to its screen ("[ERROR] [time]: ..."); rosout.log writes "ERROR /node".
  const std::regex error_line(R"(\[ERROR\]|\[ FATAL\]|\[FATAL\]|^\S+ (ERROR|FATAL) /)");
  for (const fs::path& f : files) {
    for (const std::string& l : lines(f)) {
      bool bad = std::regex_search(l, error_line);
      for (const std::string& p : kLoadFailures) bad = bad || l.find(p) != std::string::npos;
      if (bad) found.push_back(f.filename().string() + ": " + l.substr(0, 400));
    }
  }
  return found;
}

struct Expected {
  std::string what;
  std::vector<Rgb> colours;  // the first as drawn over the lane fill
  int min_pixels;
};

cv::Rect tileRect(int panel) {
  return {((panel - 1) % 2) * kTileWidth, ((panel - 1) / 2) * kTileHeight, kTileWidth, kTileHeight};
}

bool waitFor(const fs::path& file, int seconds) {
  for (int i = 0; i < seconds * 10; ++i) {
    if (fs::exists(file)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

std::string slurp(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

class Snapshot : public ::testing::Test {
 protected:
  // Takes the snapshot once: 5 s into the bag, the scene of make snapshot's docs/snapshots/t_intersection.png, with
  // its own outputs, master and log folder; then, the scene held, the selection click.
  static void SetUpTestSuite() {
    for (const char* tool : {"Xvfb", "import"}) {
      if (!onPath(tool)) skip_ = std::string(tool) + " is not installed (Debian: xvfb, imagemagick): no snapshot";
    }
    if (!skip_.empty()) return;
    dir_ = fs::current_path() / "snapshot_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const char* port_env = std::getenv("SNAPSHOT_TEST_MASTER_PORT");
    const int port = port_env != nullptr ? std::atoi(port_env) : freePort(12111);
    const fs::path exit_file = dir_ / "exit_code";
    fs::create_directories(rosHome());
    // Core dumps on (when the hard limit allows), so a node that crashes leaves the evidence.
    const std::string cmd =
        "(ulimit -c unlimited 2> /dev/null; ROS_HOME='" + rosHome().string() + "' SNAPSHOT_OUT='" + png().string() +
        "' SNAPSHOT_LOG='" + launchLog().string() + "' SNAPSHOT_MASTER_PORT=" + std::to_string(port) +
        " ROS_LOG_DIR='" + logDir().string() + "' SNAPSHOT_BAG_TIME=5 SNAPSHOT_HOLD='" + holdFile().string() +
        "' bash '" ILG_SOURCE_DIR "/scripts/snapshot.sh' t_intersection builtin:t_intersection 1013 60 > '" +
        (dir_ / "snapshot.out").string() + "' 2>&1; echo $? > '" + exit_file.string() + "') &";
    run_ = cmd;
    if (std::system(cmd.c_str()) != 0) return;
    // The capture comes within the script's 60 s plus start-up and the bag's generation.
    for (int i = 0; i < 1200 && !fs::exists(holdFile()) && !fs::exists(exit_file); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (fs::exists(holdFile())) {
      captured_ = true;
      select(slurp(holdFile()));
      fs::remove(holdFile());
    }
    if (waitFor(exit_file, 60)) exit_code_ = std::atoi(slurp(exit_file).c_str());
  }

  // With the Select tool ('s' over the lane-grid view: without a window manager the keys go to the window under the
  // pointer) a click on a cell, and the screen captured again.
  static void select(std::string display) {
    display.erase(display.find_last_not_of(" \n") + 1);
    if (!onPath("xdotool")) {
      select_skip_ = "xdotool is not installed (Debian: xdotool): no selection click";
      return;
    }
    const cv::Mat img = cv::imread(png().string(), cv::IMREAD_COLOR);
    if (img.empty()) return;
    const cv::Rect view = viewArea(img, tileRect(4));
    // A Free pixel amid Free ones (the most in a 9 x 9 window): inside the grid however the next message moves
    // things by a cell before the click (Protected cells travel with the car behind them).
    const std::vector<Rgb> green = cellColours(LaneGridCell::FREE);
    cv::Mat free(view.height, view.width, CV_8U);
    for (int y = 0; y < view.height; ++y) {
      for (int x = 0; x < view.width; ++x)
        free.at<uint8_t>(y, x) = countNear(img, {view.x + x, view.y + y, 1, 1}, green);
    }
    int best = 0;
    for (int y = 4; y + 4 < view.height; ++y) {
      for (int x = 4; x + 4 < view.width; ++x) {
        if (free.at<uint8_t>(y, x) == 0) continue;
        const int n = cv::countNonZero(free(cv::Rect(x - 4, y - 4, 9, 9)));
        if (n > best) {
          best = n;
          click_ = {view.x + x, view.y + y};
        }
      }
    }
    if (best == 0) return;
    const std::string xdo = "DISPLAY=" + display + " xdotool";
    const std::string centre = std::to_string(view.x + view.width / 2) + " " + std::to_string(view.y + 10);
    clicked_ = std::system((xdo + " mousemove " + centre + " sleep 0.3 key s sleep 0.5 mousemove " +
                            std::to_string(click_.x) + " " + std::to_string(click_.y) + " sleep 0.3 click 1")
                               .c_str()) == 0;
    // RViz draws the box and fills the Selection overlay at its own pace: with software GL on a loaded machine a
    // frame can take a second or more. Captured again every 0.5 s until both show (20 s at the most); the test
    // checks the last capture.
    const cv::Rect overlay = overlayRect(view, click_);
    for (int i = 0; i < 40; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      std::system(("import -display " + display + " -window root '" + selectedPng().string() + "'").c_str());
      const cv::Mat after = cv::imread(selectedPng().string(), cv::IMREAD_COLOR);
      if (after.size() != img.size()) continue;
      if (newCyanPixels(img, after, view, nullptr) >= 6 && lightPixels(after, overlay) > overlay.area() / 2) break;
    }
  }

  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(captured_) << run_ << "\n" << tail(dir_ / "snapshot.out", 20) << tail(launchLog(), 20);
  }

  static fs::path png() { return dir_ / "t_intersection.png"; }
  static fs::path selectedPng() { return dir_ / "t_intersection_selected.png"; }
  static fs::path launchLog() { return dir_ / "roslaunch.log"; }
  static fs::path logDir() { return dir_ / "ros_log"; }
  static fs::path rosHome() { return dir_ / "ros_home"; }
  static fs::path holdFile() { return dir_ / "hold"; }

  static inline std::string skip_, select_skip_, run_;
  static inline fs::path dir_;
  static inline bool captured_ = false, clicked_ = false;
  static inline int exit_code_ = -1;
  static inline cv::Point click_{-1, -1};
};

TEST_F(Snapshot, ScriptEndsCleanlyAndNoPluginFailsToLoad) {
  EXPECT_EQ(exit_code_, 0) << tail(dir_ / "snapshot.out", 20);
  for (const std::string& p : logProblems(launchLog(), logDir())) ADD_FAILURE() << p;
  // A node that crashes while roslaunch stops the scene is not reported as dead: its core file is the evidence
  // (with core_pattern "core", into the node's working folder: ROS_HOME, set for the script).
  for (const auto& e : fs::directory_iterator(rosHome())) {
    if (e.path().filename().string().rfind("core", 0) == 0) ADD_FAILURE() << "a node dumped core: " << e.path();
  }
}

TEST_F(Snapshot, EachPanelShowsItsColoursAndNoDisplayIsInError) {
  const cv::Mat img = cv::imread(png().string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << png();
  ASSERT_EQ(img.cols, 2 * kTileWidth);
  ASSERT_EQ(img.rows, 2 * kTileHeight);

  // Panel by panel, from the palettes the displays and markers draw with and the alphas in rviz/four_panel_*.rviz.
  // A threshold asks for a few cells' or lines' worth of pixels (the thresholds of the four-window view, whose 3-D
  // views were 320 x 360 at 3 px/m; now 700 x 428 at 4.5 px/m, where a 1 m cell inside its outlines is about
  // 3 x 14 px, a 1 px polygon edge 100 px or more across the view).
  const std_msgs::ColorRGBA keeping = rg::interactionColour(core::InteractionType::Keeping, 1, 1.0f);
  const std_msgs::ColorRGBA merging = rg::interactionColour(core::InteractionType::Merging, 1, 1.0f);
  const std::vector<std::vector<Expected>> panels = {
      // 1 operational: the free-space polygon (rviz/Polygon, Color 0; 255; 0, opaque lines).
      {{"free-space polygon green", {{0, 255, 0}}, 40}},
      // 2 tactical: the AreaOfInterest display (Alpha 0.85), the ego's lanes keeping blue, the lanes from the
      // left merging red.
      {{"AOI keeping blue", {onLane(keeping, 0.85)}, 500}, {"AOI merging red", {onLane(merging, 0.85)}, 500}},
      // 3 strategic: the intended path (rviz/Path, Color 25; 90; 255, opaque) and the interacting lanes' markers
      // (area_of_interest_markers at alpha 0.75) merging red.
      {{"intended path blue", {{25, 90, 255}}, 100}, {"interacting lanes merging red", {onLane(merging, 0.75)}, 500}},
      // 4 lane grid: the LaneGrid display (Alpha 0.85): Free all along the lanes, Protected upstream of the car
      // coming from the left and of the cars standing across its lane, Hidden behind them at the intersection.
      {{"Free green", cellColours(LaneGridCell::FREE), 500},
       {"Protected purple", cellColours(LaneGridCell::PROTECTED), 40},
       {"Hidden red", cellColours(LaneGridCell::HIDDEN), 40}},
  };
  // A display in error (or the Global Status) turns the view's status line, right of its title, to RViz's error red
  // (StatusProperty::statusColor), saying which display.
  const Rgb error_red{192, 32, 32};
  for (int p = 1; p <= 4; ++p) {
    const cv::Rect tile = tileRect(p);
    const cv::Rect view = viewArea(img, tile);
    SCOPED_TRACE("panel " + std::to_string(p) + ", view at " + std::to_string(view.x) + "," + std::to_string(view.y) +
                 " size " + std::to_string(view.width) + "x" + std::to_string(view.height));
    // Large enough to read the lane summaries: the whole tile but the status line.
    ASSERT_GE(view.width, kTileWidth - 10) << "no full-width 3-D view in this tile";
    ASSERT_GE(view.height, kTileHeight - 40) << "no 3-D view under the status line in this tile";
    for (const Expected& e : panels[static_cast<std::size_t>(p - 1)]) {
      const int n = countNear(img, view, e.colours);
      std::printf("panel %d: %-30s (%3.0f, %3.0f, %3.0f) %6d pixels (at least %d)\n", p, e.what.c_str(), e.colours[0].r,
                  e.colours[0].g, e.colours[0].b, n, e.min_pixels);
      EXPECT_GE(n, e.min_pixels) << e.what;
    }
    const cv::Rect status_line(tile.x, tile.y, tile.width, view.y - tile.y);
    ASSERT_GE(status_line.height, 15) << "no title and status line above the view";
    const int red = countNear(img, status_line, {error_red});
    std::printf("panel %d: error red in the status line %d pixels\n", p, red);
    EXPECT_LT(red, 20) << "a display or the global status is in error (the status line in red)";
  }
}

TEST_F(Snapshot, ClickingACellListsItInTheSelectionPanel) {
  if (!select_skip_.empty()) GTEST_SKIP() << select_skip_;
  ASSERT_GE(click_.x, 0) << "no Free cell to click in the lane-grid view";
  ASSERT_TRUE(clicked_) << "xdotool failed";
  const cv::Mat before = cv::imread(png().string(), cv::IMREAD_COLOR);
  const cv::Mat after = cv::imread(selectedPng().string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(after.empty()) << selectedPng();
  const cv::Rect view = viewArea(before, tileRect(4));
  // The selected cell's box around the click: a cell's outline of a few pixels, not the box of a bigger object (the
  // lane map) that a click beside the cells would select. The box stays in the map frame while the camera follows
  // the ego: allow for the ego's move between the click and the capture.
  cv::Rect box;
  const int cyan = newCyanPixels(before, after, view, &box);
  ASSERT_GE(cyan, 6) << "no selection box in the lane-grid view after the click at " << click_;
  std::printf("selection box %dx%d at %d,%d, click at %d,%d\n", box.width, box.height, box.x, box.y, click_.x,
              click_.y);
  EXPECT_LT(box.width, 30) << "not one cell's box";
  EXPECT_LT(box.height, 30) << "not one cell's box";
  const cv::Rect near_box(box.x - 8, box.y - 8, box.width + 16, box.height + 16);
  EXPECT_TRUE(near_box.contains(click_)) << "the box is not around the clicked cell";
  // The Selection overlay appears in the view's corner farthest from the click with the cell's group and its 11
  // lines of dark text on white: a light area (the scene there is dark) that holds a dozen lines of text.
  const cv::Rect overlay = overlayRect(view, click_);
  const int light = lightPixels(after, overlay), light_before = lightPixels(before, overlay);
  int text_rows = 0;
  for (int y = overlay.y; y < overlay.y + overlay.height; ++y) {
    int dark_in_row = 0;
    for (int x = overlay.x; x < overlay.x + overlay.width; ++x) {
      const cv::Vec3b a = after.at<cv::Vec3b>(y, x);
      dark_in_row += a[0] < 120 && a[1] < 120 && a[2] < 120;
    }
    text_rows += dark_in_row >= 3;
  }
  const int area = overlay.area();
  std::printf("selection overlay at %d,%d: light %d of %d pixels (before the click %d), %d rows with text\n", overlay.x,
              overlay.y, light, area, light_before, text_rows);
  ASSERT_GT(light, area / 2) << "no Selection overlay in the corner farthest from the click";
  EXPECT_LT(light_before, area / 10) << "the overlay's corner was light before the click";
  // 12 lines of text (the group and its 11 values) of about 9 px rows each; the tree's header alone has one line.
  EXPECT_GT(text_rows, 70) << "the Selection overlay lists nothing for the clicked cell";
}
