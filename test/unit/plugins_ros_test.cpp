// Every class declared in nodelet_plugins.xml is found and instantiated through pluginlib (as a nodelet manager
// does), so a typo in the XML or a missing PLUGINLIB_EXPORT_CLASS fails here rather than on the car.

#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_loader.hpp>
#include <rviz/display.h>

namespace {
std::vector<std::string> declaredClasses(const std::string& file) {
  std::ifstream in(std::string(ILG_SOURCE_DIR) + "/" + file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string xml = ss.str();
  std::vector<std::string> declared;
  const std::regex name_re(R"re(<class\s+name="([^"]+)")re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), name_re); it != std::sregex_iterator(); ++it) {
    declared.push_back((*it)[1]);
  }
  return declared;
}
}  // namespace

// RViz displays need a running RViz to be constructed; here: exported and their library loads.
TEST(Plugins, EveryDeclaredRvizDisplayIsExported) {
  const std::vector<std::string> declared = declaredClasses("rviz_plugins.xml");
  ASSERT_GE(declared.size(), 1u);
  pluginlib::ClassLoader<rviz::Display> loader("rviz", "rviz::Display");
  for (const std::string& c : declared) {
    ASSERT_TRUE(loader.isClassAvailable(c)) << c << " is not exported through package.xml";
    EXPECT_NO_THROW(loader.loadLibraryForClass(c)) << c;
    EXPECT_TRUE(loader.isClassLoaded(c)) << c;
  }
}

TEST(Plugins, EveryDeclaredNodeletLoads) {
  std::ifstream in(std::string(ILG_SOURCE_DIR) + "/nodelet_plugins.xml");
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string xml = ss.str();
  std::vector<std::string> declared;
  const std::regex name_re(R"re(<class\s+name="([^"]+)")re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), name_re); it != std::sregex_iterator(); ++it) {
    declared.push_back((*it)[1]);
  }
  ASSERT_GE(declared.size(), 5u);
  pluginlib::ClassLoader<nodelet::Nodelet> loader("nodelet", "nodelet::Nodelet");
  for (const std::string& c : declared) {
    EXPECT_TRUE(loader.isClassAvailable(c)) << c << " is not exported through package.xml";
    try {
      boost::shared_ptr<nodelet::Nodelet> n = loader.createInstance(c);
      EXPECT_TRUE(n != nullptr) << c;
    } catch (const pluginlib::PluginlibException& e) {
      ADD_FAILURE() << c << ": " << e.what();
    }
  }
}
