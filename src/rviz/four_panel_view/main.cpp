// four_panel_view CONFIG.rviz...: the paper's four-panel view in one window (launch/four_panel.launch), one librviz
// view per .rviz file, 2 x 2 in the order given. Private parameters: ~width, ~height (the window [px], default
// 1400 x 900, placed at the screen's top left). Exits 1 when a file cannot be read.
//
// Drawing starts once the window's layout has settled and ends before anything is torn down: no GL window changes
// size while it is drawn (tried against the crashes of issue 18, which it did not cure: README "The four-panel
// view"). Shutdown runs on the GUI thread in order: SIGINT/SIGTERM (roslaunch) only set a flag; the event loop ends,
// the views (displays, subscriptions, tf) are destroyed, then ros::shutdown() (roscpp's own SIGINT handler would run it
// on roscpp's poll thread while the GUI thread still draws).

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <execinfo.h>
#include <unistd.h>

#include <ros/ros.h>
#include <rviz/ogre_helpers/render_system.h>
#include <QApplication>
#include <QTime>
#include <QTimer>

#include "four_panel_view.h"

// Last: Xlib defines Bool, Status, None, ... that Qt's headers use as names.
#include <X11/Xlib.h>

namespace {
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int /*signal*/) { g_stop = 1; }

// Qt's xcb platform silences every Xlib error of the process (its handler returns 0), Ogre's and Mesa's GLX
// connections included: a GL drawable that is gone or mis-sized would go unnoticed. Said here, with the stack that
// read the error.
int logXError(Display* display, XErrorEvent* e) {
  char text[160] = "";
  XGetErrorText(display, e->error_code, text, sizeof(text));
  std::fprintf(stderr, "four_panel_view: X error %d (%s), request %d.%d, resource 0x%lx, serial %lu, display %p\n",
               e->error_code, text, e->request_code, e->minor_code, e->resourceid, e->serial,
               static_cast<void*>(display));
  void* frames[32];
  const int n = backtrace(frames, 32);
  backtrace_symbols_fd(frames, n, STDERR_FILENO);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "four_panel_view", ros::init_options::AnonymousName | ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  QApplication app(argc, argv);
  if (std::getenv("ILG_X_ERRORS") != nullptr) XSetErrorHandler(logXError);
  // Before the first view creates RViz's render system: single-sampled windows. RViz asks for 4x multisampling,
  // which with Mesa's software renderer costs four times the fragment work and a resolve in every swap.
  rviz::RenderSystem::disableAntiAliasing();
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) files.emplace_back(argv[i]);
  // Debugging aid: ILG_FOUR_PANEL_ONLY=N loads only the N-th file (1-based), to see what one view alone does.
  if (const char* only = std::getenv("ILG_FOUR_PANEL_ONLY")) {
    const int n = std::atoi(only);
    if (n >= 1 && n <= static_cast<int>(files.size())) files = {files[static_cast<std::size_t>(n - 1)]};
  }
  if (files.empty() || files.size() > 4) {
    std::fprintf(stderr, "usage: four_panel_view CONFIG.rviz... (one to four RViz files)\n");
    return 1;
  }
  ros::NodeHandle pnh("~");
  int width = 1400, height = 900;
  pnh.param("width", width, width);
  pnh.param("height", height, height);
  if (width < 200 || height < 200) {
    ROS_FATAL("four_panel_view: ~width and ~height must be at least 200 px (got %d x %d)", width, height);
    return 1;
  }
  int code = 0;
  try {
    interaction_lane_grid::rviz_view::FourPanelView view(files);
    view.setGeometry(0, 0, width, height);
    view.show();
    // Drawing starts once the layout has settled: the same view sizes in three checks 0.1 s apart (10 s at most).
    std::vector<QSize> sizes;
    int quiet = 0;
    for (int i = 0; i < 100 && quiet < 3; ++i) {
      const QTime until = QTime::currentTime().addMSecs(100);
      while (QTime::currentTime() < until) app.processEvents(QEventLoop::AllEvents, 20);
      const std::vector<QSize> now = view.viewSizes();
      quiet = now == sizes && view.isVisible() ? quiet + 1 : 0;
      sizes = now;
    }
    view.start();
    QTimer stop_check;
    QObject::connect(&stop_check, &QTimer::timeout, [&app] {
      if (g_stop != 0 || !ros::ok()) app.quit();
    });
    stop_check.start(50);
    code = app.exec();
  } catch (const std::exception& e) {
    ROS_FATAL("four_panel_view: %s", e.what());
    code = 1;
  }
  // The views are gone (no display, subscription or timer left): now ROS may go.
  ros::shutdown();
  return code;
}
