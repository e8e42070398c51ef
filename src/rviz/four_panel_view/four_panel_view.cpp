#include "four_panel_view.h"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include <OgreMaterialManager.h>
#include <OgreRenderWindow.h>
#include <ros/node_handle.h>
#include <rviz/config.h>
#include <rviz/display_group.h>
#include <rviz/failed_display.h>
#include <rviz/properties/property_tree_model.h>
#include <rviz/properties/property_tree_widget.h>
#include <rviz/properties/status_property.h>
#include <rviz/render_panel.h>
#include <rviz/selection/selection_manager.h>
#include <rviz/visualization_manager.h>
#include <rviz/yaml_config_reader.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <QElapsedTimer>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QMouseEvent>
#include <QResizeEvent>
#include <QTimer>
#include <QVBoxLayout>

namespace interaction_lane_grid {
namespace rviz_view {

namespace {
constexpr int kBarHeight = 22;  // title and status line above each view [px]

struct Worst {
  rviz::StatusProperty::Level level = rviz::StatusProperty::Ok;
  QString text;
  int problems = 0;  // statuses at Warn or Error
};

// The worst leaf status under `p`: a display's "Status" list holds one StatusProperty per topic, transform, ...;
// the root group's is "Global Status" (fixed frame). The text names the display.
void collectStatus(const rviz::Property* p, Worst* worst) {
  for (int i = 0; i < p->numChildren(); ++i) {
    const rviz::Property* c = p->childAt(i);
    // A display whose plugin did not load has no status, only its error.
    if (const auto* failed = dynamic_cast<const rviz::FailedDisplay*>(c)) {
      ++worst->problems;
      worst->level = rviz::StatusProperty::Error;
      worst->text = failed->getName() + ": the plugin of " + failed->getClassId() + " did not load";
      continue;
    }
    const auto* s = dynamic_cast<const rviz::StatusProperty*>(c);
    if (s != nullptr && c->numChildren() == 0 && s->getLevel() > rviz::StatusProperty::Ok) {
      ++worst->problems;
      if (s->getLevel() > worst->level || worst->text.isEmpty()) {
        const rviz::Property* list = c->getParent();
        const rviz::Property* owner = list != nullptr ? list->getParent() : nullptr;
        const QString who = owner == nullptr || owner->getName() == "root" ? QString("Global") : owner->getName();
        worst->level = s->getLevel();
        worst->text = who + ": " + c->getName() + ": " + c->getValue().toString();
      }
    }
    collectStatus(c, worst);
  }
}

// Debugging aid: ILG_LOG_RESIZE=1 logs (stderr) every resize and move of a render panel, the start of drawing,
// and every frame whose Ogre render window size differs from its panel's, with the time since start-up [ms], to
// see whether a GL window changes size while it is drawn.
bool logResize() {
  static const bool on = std::getenv("ILG_LOG_RESIZE") != nullptr;
  return on;
}
qint64 sinceStartMs() {
  static QElapsedTimer clock = [] {
    QElapsedTimer c;
    c.start();
    return c;
  }();
  return clock.elapsed();
}

// Every VisualizationManager creates RViz's eight colour materials by name and throws when they exist: a later
// manager gets new ones of the same definition (objects of the earlier managers keep theirs: MaterialPtr is shared).
void releaseColourMaterials() {
  Ogre::MaterialManager& materials = Ogre::MaterialManager::getSingleton();
  for (const char* shade : {"RVIZ/", "RVIZ/Shaded"}) {
    for (const char* colour : {"Red", "Green", "Blue", "Cyan"}) {
      const std::string name = std::string(shade) + colour;
      if (materials.resourceExists(name))
        materials.remove(name, Ogre::ResourceGroupManager::DEFAULT_RESOURCE_GROUP_NAME);
    }
  }
}
}  // namespace

ViewTile::ViewTile(const std::string& config_file, const std::shared_ptr<tf2_ros::Buffer>& tf_buffer,
                   const std::shared_ptr<tf2_ros::TransformListener>& tf_listener, QWidget* parent)
    : QFrame(parent) {
  rviz::YamlConfigReader reader;
  rviz::Config config;
  reader.readFile(config, QString::fromStdString(config_file));
  if (reader.error()) {
    throw std::runtime_error("cannot read " + config_file + ": " + reader.errorMessage().toStdString());
  }
  QString title = QString::fromStdString(config_file);
  config.mapGetString("Title", &title);

  title_ = new QLabel(title);
  QFont bold = title_->font();
  bold.setBold(true);
  title_->setFont(bold);
  status_ = new QLabel;
  status_->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
  status_->setFont(bold);
  // A status that changes must not move or resize a GL window: its width is what the (constant) title leaves.
  title_->setSizePolicy(QSizePolicy::Fixed, QSizePolicy::Fixed);
  status_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Fixed);
  auto* bar = new QHBoxLayout;
  bar->setContentsMargins(6, 0, 6, 0);
  bar->addWidget(title_);
  bar->addWidget(status_, 1);
  auto* bar_widget = new QWidget;
  bar_widget->setLayout(bar);
  bar_widget->setFixedHeight(kBarHeight);

  panel_ = new rviz::RenderPanel;
  auto* layout = new QVBoxLayout;
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(0);
  layout->addWidget(bar_widget);
  layout->addWidget(panel_, 1);
  setLayout(layout);

  releaseColourMaterials();
  manager_ = new rviz::VisualizationManager(panel_, nullptr, tf_buffer, tf_listener);
  panel_->initialize(manager_->getSceneManager(), manager_);
  manager_->initialize();
  manager_->load(config.mapGetChild("Visualization Manager"));
  manager_->stopUpdate();  // until FourPanelView::start

  // A native child window of the render panel's native window, so it stacks above the GL drawing.
  selection_ = new rviz::PropertyTreeWidget(panel_);
  selection_->setAttribute(Qt::WA_NativeWindow);
  selection_->setModel(manager_->getSelectionManager()->getPropertyModel());
  selection_->resize(kSelectionWidth, kSelectionHeight);
  selection_->hide();
  panel_->installEventFilter(this);
  rviz::PropertyTreeModel* model = manager_->getSelectionManager()->getPropertyModel();
  // Checked once the model's change is complete (a new selection removes the old rows, then adds the new ones).
  const auto later = [this] { QTimer::singleShot(0, this, &ViewTile::updateSelection); };
  connect(model, &QAbstractItemModel::rowsInserted, this, later);
  connect(model, &QAbstractItemModel::rowsRemoved, this, later);
  connect(model, &QAbstractItemModel::modelReset, this, later);

  auto* timer = new QTimer(this);
  connect(timer, &QTimer::timeout, this, &ViewTile::updateStatus);
  timer->start(250);
  updateStatus();
}

ViewTile::~ViewTile() {
  // Before the render panel (a child widget, deleted after this body) goes.
  delete manager_;
}

void ViewTile::updateStatus() {
  Worst worst;
  collectStatus(manager_->getRootDisplayGroup(), &worst);
  if (worst.level == rviz::StatusProperty::Ok) {
    status_->setText("Ok");
    status_->setStyleSheet("");
    status_->setToolTip("");
    return;
  }
  QString text = rviz::StatusProperty::statusWord(worst.level) + " " + worst.text;
  if (worst.problems > 1) text += QString(" (+%1 more)").arg(worst.problems - 1);
  status_->setToolTip(text);
  status_->setText(status_->fontMetrics().elidedText(text, Qt::ElideRight, status_->width()));
  status_->setStyleSheet("color: " + rviz::StatusProperty::statusColor(worst.level).name());
}

bool ViewTile::eventFilter(QObject* watched, QEvent* event) {
  if (watched == panel_ && event->type() == QEvent::MouseButtonPress) {
    last_press_ = static_cast<QMouseEvent*>(event)->pos();
  }
  if (watched == panel_ && event->type() == QEvent::Resize && logResize()) {
    const auto* e = static_cast<QResizeEvent*>(event);
    std::fprintf(stderr, "four_panel_view: %lld ms: %s: render panel resized %dx%d -> %dx%d\n",
                 static_cast<long long>(sinceStartMs()), qPrintable(title_->text()), e->oldSize().width(),
                 e->oldSize().height(), e->size().width(), e->size().height());
  }
  if (watched == panel_ && event->type() == QEvent::Move && logResize()) {
    std::fprintf(stderr, "four_panel_view: %lld ms: %s: render panel moved to %d,%d\n",
                 static_cast<long long>(sinceStartMs()), qPrintable(title_->text()), panel_->x(), panel_->y());
  }
  return QFrame::eventFilter(watched, event);
}

void ViewTile::updateSelection() {
  const bool any = manager_->getSelectionManager()->getPropertyModel()->rowCount() > 0;
  if (any) {
    // Not over what was just selected.
    const int x =
        last_press_.x() < panel_->width() / 2 ? panel_->width() - kSelectionWidth - kSelectionMargin : kSelectionMargin;
    const int y = last_press_.y() < panel_->height() / 2 ? panel_->height() - kSelectionHeight - kSelectionMargin
                                                         : kSelectionMargin;
    selection_->move(x, y);
  }
  selection_->setVisible(any);
  if (any) selection_->raise();
}

FourPanelView::FourPanelView(const std::vector<std::string>& config_files, QWidget* parent)
    : QWidget(parent),
      tf_buffer_(std::make_shared<tf2_ros::Buffer>()),
      // Without a thread of its own (issue 18's heap corruption): tf2 0.7.6 runs the displays' tf2_ros::MessageFilter
      // callbacks on the thread that receives a transform, after unlocking, through references into its callback
      // map (BufferCore::testTransformableRequests); a filter the GUI thread clears meanwhile (Display::reset, on a
      // fixed-frame change or a time reset) or deletes (a view closed) is then used after it was freed. /tf and
      // /tf_static come through the global queue instead, which every VisualizationManager update spins on the GUI
      // thread (ros::spinOnce), where the filters are cleared and deleted too.
      tf_listener_(std::make_shared<tf2_ros::TransformListener>(*tf_buffer_, ros::NodeHandle(), false)) {
  if (logResize()) sinceStartMs();  // the log's clock starts here
  setWindowTitle("interaction_lane_grid: four-panel view");
  auto* grid = new QGridLayout;
  grid->setContentsMargins(0, 0, 0, 0);
  grid->setSpacing(0);
  for (std::size_t i = 0; i < config_files.size(); ++i) {
    auto* tile = new ViewTile(config_files[i], tf_buffer_, tf_listener_, this);
    grid->addWidget(tile, static_cast<int>(i / 2), static_cast<int>(i % 2));
    tiles_.push_back(tile);
  }
  for (int c = 0; c < 2; ++c) grid->setColumnStretch(c, 1);
  for (int r = 0; r < grid->rowCount(); ++r) grid->setRowStretch(r, 1);
  setLayout(grid);
  for (ViewTile* tile : tiles_) {
    connect(tile->manager(), &rviz::VisualizationManager::preUpdate, this, [this, tile] { drawOnly(tile); });
  }
}

FourPanelView::~FourPanelView() = default;

void FourPanelView::start() {
  if (logResize()) {
    std::fprintf(stderr, "four_panel_view: %lld ms: drawing starts\n", static_cast<long long>(sinceStartMs()));
  }
  for (ViewTile* tile : tiles_) tile->manager()->startUpdate();
}

std::vector<QSize> FourPanelView::viewSizes() const {
  std::vector<QSize> sizes;
  for (const ViewTile* tile : tiles_) sizes.push_back(tile->renderPanel()->size());
  return sizes;
}

void FourPanelView::drawOnly(const ViewTile* tile) {
  for (const ViewTile* t : tiles_) t->renderPanel()->getRenderWindow()->setAutoUpdated(t == tile);
  if (logResize()) {
    const Ogre::RenderWindow* w = tile->renderPanel()->getRenderWindow();
    const QSize panel = tile->renderPanel()->size();
    if (static_cast<int>(w->getWidth()) != panel.width() || static_cast<int>(w->getHeight()) != panel.height()) {
      std::fprintf(stderr, "four_panel_view: %lld ms: frame of a %ux%u render window in a %dx%d panel\n",
                   static_cast<long long>(sinceStartMs()), w->getWidth(), w->getHeight(), panel.width(),
                   panel.height());
    }
  }
}

}  // namespace rviz_view
}  // namespace interaction_lane_grid
