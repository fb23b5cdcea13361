#include "app/view_script.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "app/options.h"

namespace isopoint {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

double finiteNumber(const std::string& text) {
  std::size_t used = 0;
  double v = std::stod(text, &used);
  if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument("not a finite number: '" + text + "'");
  return v;
}

}  // namespace

std::vector<ViewAction> parseViewScript(const std::string& text, const std::string& fileName) {
  std::vector<ViewAction> actions;
  std::istringstream in(text);
  std::string raw;
  CameraSpec camera;  // camera actions change only the keys they name
  for (int lineNo = 1; std::getline(in, raw); ++lineNo) {
    std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    std::size_t space = line.find_first_of(" \t");
    std::string verb = line.substr(0, space), arg = space == std::string::npos ? "" : trim(line.substr(space));
    ViewAction a{};
    a.line = lineNo;
    try {
      auto needArg = [&](bool wanted) {
        if (wanted && arg.empty()) throw std::invalid_argument("'" + verb + "' needs an argument");
        if (!wanted && !arg.empty()) throw std::invalid_argument("'" + verb + "' takes no argument");
      };
      if (verb == "camera") {
        needArg(true);
        parseCamera(arg, camera);
        a.kind = ViewAction::Kind::Camera;
        a.camera = camera;
        a.cameraText = arg;
      } else if (verb == "iso" || verb == "gradient") {
        needArg(true);
        a.kind = verb == "iso" ? ViewAction::Kind::Iso : ViewAction::Kind::Gradient;
        a.value = finiteNumber(arg);
      } else if (verb == "method") {
        needArg(true);
        if (arg != "predictor" && arg != "pss" && arg != "raycast" && arg != "mesh")
          throw std::invalid_argument("unknown method '" + arg + "' (predictor, pss, raycast, mesh)");
        a.kind = ViewAction::Kind::Method;
        a.text = arg;
      } else if (verb == "size") {
        needArg(true);
        glm::ivec2 size = parseSize(arg);
        a.kind = ViewAction::Kind::Size;
        a.width = size.x;
        a.height = size.y;
      } else if (verb == "wait" || verb == "quit") {
        needArg(false);
        a.kind = verb == "wait" ? ViewAction::Kind::Wait : ViewAction::Kind::Quit;
      } else if (verb == "screenshot" || verb == "capture") {
        needArg(true);
        a.kind = verb == "screenshot" ? ViewAction::Kind::Screenshot : ViewAction::Kind::Capture;
        a.text = arg;
      } else {
        throw std::invalid_argument("unknown action '" + verb +
                                    "' (camera, iso, gradient, method, size, wait, screenshot, capture, quit)");
      }
    } catch (const std::exception& e) {
      throw std::invalid_argument(fileName + ":" + std::to_string(lineNo) + ": " + e.what());
    }
    actions.push_back(a);
  }
  return actions;
}

std::vector<ViewAction> loadViewScript(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot read the script");
  std::ostringstream text;
  text << f.rdbuf();
  return parseViewScript(text.str(), path);
}

}  // namespace isopoint
