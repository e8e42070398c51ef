#pragma once

// The paper's figure 6 in one window: four librviz render panels in a 2 x 2 grid, each with its own
// VisualizationManager (display set, camera, tools) loaded from an .rviz file, all in one process and one GL
// context group. Above each view its title and the worst status of its displays (RViz's error red when one is in
// error); a view's Selection panel appears over the view, in the corner farthest from the last click, while something
// is selected there.

#include <memory>
#include <string>
#include <vector>

#include <QFrame>
#include <QPoint>
#include <QSize>
#include <QWidget>

class QLabel;

namespace rviz {
class PropertyTreeWidget;
class RenderPanel;
class VisualizationManager;
}  // namespace rviz
namespace tf2_ros {
class Buffer;
class TransformListener;
}  // namespace tf2_ros

namespace interaction_lane_grid {
namespace rviz_view {

/// One view: title and status line, render panel; the Selection overlay inside the render panel.
class ViewTile : public QFrame {
  Q_OBJECT
 public:
  /// The Selection overlay [px], kSelectionMargin from the view's edges (the snapshot test looks for it there).
  static constexpr int kSelectionWidth = 330;
  static constexpr int kSelectionHeight = 270;
  static constexpr int kSelectionMargin = 6;

  /// Loads `config_file` (an .rviz file: its "Visualization Manager" section; its "Title" names the view). Throws
  /// std::runtime_error when the file cannot be read.
  ViewTile(const std::string& config_file, const std::shared_ptr<tf2_ros::Buffer>& tf_buffer,
           const std::shared_ptr<tf2_ros::TransformListener>& tf_listener, QWidget* parent);
  ~ViewTile() override;

  rviz::VisualizationManager* manager() const { return manager_; }
  rviz::RenderPanel* renderPanel() const { return panel_; }

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 private Q_SLOTS:
  void updateStatus();
  void updateSelection();

 private:
  QPoint last_press_;  // in the render panel
  QLabel* title_;
  QLabel* status_;
  rviz::RenderPanel* panel_;
  rviz::PropertyTreeWidget* selection_;
  rviz::VisualizationManager* manager_;
};

/// The window: the tiles in reading order (1 top left, 2 top right, 3 bottom left, 4 bottom right).
class FourPanelView : public QWidget {
  Q_OBJECT
 public:
  explicit FourPanelView(const std::vector<std::string>& config_files, QWidget* parent = nullptr);
  ~FourPanelView() override;

  /// Starts drawing (the managers' updates). Call once the window is shown at its size: the views load stopped, so
  /// that no GL window is drawn into while the layout still resizes it.
  void start();
  /// The render panels' sizes, to see the layout settle.
  std::vector<QSize> viewSizes() const;

 private:
  /// Every manager's update ends in Ogre::Root::renderOneFrame, which draws every auto-updated window: before a
  /// manager updates, only its own view is left auto-updated, so each view is drawn by its manager at its rate
  /// instead of every view by all four.
  void drawOnly(const ViewTile* tile);

  std::shared_ptr<tf2_ros::Buffer> tf_buffer_;
  std::shared_ptr<tf2_ros::TransformListener> tf_listener_;
  std::vector<ViewTile*> tiles_;
};

}  // namespace rviz_view
}  // namespace interaction_lane_grid
